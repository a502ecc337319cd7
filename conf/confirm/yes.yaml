# The human's green light: decided in advance: execute.
mode: "yes"  # quoted: YAML reads a bare yes as true
