"""The implementation of the public API that :mod:`enginemount` exports (``__all__``)."""
