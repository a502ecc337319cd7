# The human's green light: decided in advance: do not execute.
mode: no
