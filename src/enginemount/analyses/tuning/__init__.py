"""The parts of :mod:`enginemount.analyses.mount_tuning`, split by job; import the public names from
there."""
