# The human's green light: decided in advance: do not execute.
mode: "no"  # quoted: YAML reads a bare no as false
timeout_s: null  # seconds to wait for an answer; none in time: rejected (null: wait)
