"""The parts of :mod:`enginemount.analyses.mount_identification`, split by job; import the public
names from there."""
