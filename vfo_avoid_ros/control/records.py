"""NamedTuples made on the control step's path without calling their class.

Calling a NamedTuple class runs its generated ``__new__`` through the interpreter's
generic slot path: about 0.3 us a call on CPython 3.11, and a control step makes five
(the APF terms, the scheduled reference sample, a reference sample, the law's output and
the command). ``record(cls, fields)`` makes the very same tuple from the tuple of its
fields in a fraction of that. Every field goes in, in order, defaults included: the
count is not checked here (test/control/test_records.py checks each place that uses it).
"""

from __future__ import annotations

#: record(cls, fields) == cls(*fields) for a NamedTuple class ``cls`` and the tuple of
#: all its fields
record = tuple.__new__
