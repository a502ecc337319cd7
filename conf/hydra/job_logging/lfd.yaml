# lfd's logging of a run (lfd/app/logs.py): lfd.log in the run directory gets lfd's records from
# DEBUG and other libraries' from INFO; the console (stderr) lfd's from INFO and others' from
# WARNING, warnings only with quiet=true (-q), DEBUG too with hydra.verbose=lfd.
# hydra/job_logging=default (Hydra's own) or none choose another.
version: 1
formatters:
  file:
    format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
  console:
    (): lfd.app.logs.ConsoleFormatter
filters:
  console:
    (): lfd.app.logs.ConsoleFilter
handlers:
  console:
    (): lfd.app.logs.ConsoleHandler
    formatter: console
    filters: [console]
  file:
    class: logging.FileHandler
    formatter: file
    filename: ${hydra.runtime.output_dir}/lfd.log
    delay: true
loggers:
  lfd:
    level: DEBUG
root:
  level: INFO
  handlers: [console, file]
disable_existing_loggers: false
