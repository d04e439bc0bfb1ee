"""The errors recoil_uq raises on bad input: one base, one subclass per layer.

Every error about what a user gave (a parameter, an option, a study file, a result folder,
a nightly configuration) derives from :class:`RecoilUQError`, itself a ``ValueError`` so
that ``except ValueError`` keeps working. The command line catches the base, prints its
one-line message and exits 2: no traceback for bad input, whichever command it reaches.
"""

__all__ = ["RecoilUQError", "ModelError", "StudyError", "ReportError", "NightlyError"]


class RecoilUQError(ValueError):
    """Bad input to recoil_uq: the message says what, where, and the allowed values."""


class ModelError(RecoilUQError):
    """Bad model input: a parameter, a factor value or a solver option (``recoil_uq.model``)."""


class StudyError(RecoilUQError):
    """A study file, design, result folder or analysis that cannot be used (``recoil_uq.study``)."""


class ReportError(RecoilUQError):
    """A result folder that cannot be reported (``recoil_uq.report``)."""


class NightlyError(RecoilUQError):
    """A nightly configuration or history that cannot be used (``recoil_uq.nightly``)."""
