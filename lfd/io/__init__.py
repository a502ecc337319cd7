"""Files: MCAP and Foxglove (:mod:`.mcap`, :mod:`.foxglove`), recordings and their store, the SQLite task library."""
