# The human's green light: decided in advance: do not execute.
mode: "no"  # quoted: YAML reads a bare no as false
