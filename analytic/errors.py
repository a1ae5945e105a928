"""Exceptions of the analytic model.

Every error names what went wrong in the user's terms: the parameter field and its
allowed range, or the configuration quantity that became singular and its value.
"""


class TwofingerError(Exception):
    """Base class of all errors raised by twofinger."""


class ParameterError(TwofingerError, ValueError):
    """A parameter is outside its allowed range (the message names field and range)."""


class SingularConfigurationError(TwofingerError, ArithmeticError):
    """Eq. (7) cannot be solved: the two contact links are (nearly) parallel.

    Attributes:
        value: ``l̂_1 · m̂_2`` at the configuration (dimensionless).
    """

    def __init__(self, message: str, value: float):
        super().__init__(message)
        self.value = value


class ContactValidityError(TwofingerError):
    """A contact is not a valid contact of the hypothesis (off its link, wrong side)."""


class InverseKinematicsError(TwofingerError):
    """Inverse kinematics found no solution, or several (listed in ``candidates``)."""

    def __init__(self, message: str, candidates=()):
        super().__init__(message)
        self.candidates = tuple(candidates)
