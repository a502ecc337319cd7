# The human's green light: decided in advance: execute.
mode: yes
