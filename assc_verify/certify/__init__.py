"""Certified bounds: sound interval enclosures of the library's CasADi expressions over boxes
(:mod:`~assc_verify.certify.interval`) and a branch and bound for the supremum and infimum of a scalar over a box
(:mod:`~assc_verify.certify.bnb`)."""
