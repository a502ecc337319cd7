# The human's green light: decided in advance: execute.
mode: "yes"  # quoted: YAML reads a bare yes as true
timeout_s: null  # seconds to wait for an answer; none in time: rejected (null: wait)
allow_predicted_failure: false  # true: execute even when the preview predicts a failure (a person decided in advance)
