# The human's green light: insist on asking on a terminal.
mode: ask
timeout_s: null  # seconds to wait for an answer; none in time: rejected (null: wait)
