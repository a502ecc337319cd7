"""The run log, an observer of every step: the MCAP file (:mod:`.log`), what it writes per step (:mod:`.steps`,
:mod:`.online`), and the same messages streamed live to Foxglove (:mod:`.live`)."""
