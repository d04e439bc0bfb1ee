"""The ``latin_hypercube`` design kind: one point per 1/n stratum of every factor, through
its quantile function (:mod:`recoil_uq.study.kinds.uncertainty`)."""

from recoil_uq.study.kinds.uncertainty import uncertainty_kind

__all__ = ["KIND"]

KIND = uncertainty_kind("latin_hypercube")
