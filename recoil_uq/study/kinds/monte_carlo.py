"""The ``monte_carlo`` design kind: i.i.d. uniform points through each factor's quantile
function (:mod:`recoil_uq.study.kinds.uncertainty`)."""

from recoil_uq.study.kinds.uncertainty import uncertainty_kind

__all__ = ["KIND"]

KIND = uncertainty_kind("monte_carlo")
