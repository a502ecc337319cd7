# The human's green light: ask on a terminal; accept when there is none (a non-interactive run completes).
mode: auto
timeout_s: null  # seconds to wait for an answer; none in time: rejected (null: wait)
