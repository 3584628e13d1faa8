"""Control design on matrices: SQS design, Lyapunov certificates and the runtime tracking law.

This package takes matrices and reference signals only; it does not import ``wmr_mj``.
"""

from .certificate import Certificate, certify
from .sqs import SQSDesign, sqs_design, gain_from_W
from .tracking import TrackingController, linearised_feedforward

__all__ = [
    "Certificate",
    "certify",
    "SQSDesign",
    "sqs_design",
    "gain_from_W",
    "TrackingController",
    "linearised_feedforward",
]
