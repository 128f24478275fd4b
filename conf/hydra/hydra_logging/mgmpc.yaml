# Hydra's default logging of its own (launcher) lines, written above any progress bar
# (mgmpc.jobs.progress.TqdmHandler) instead of into it.
version: 1
formatters:
  simple:
    format: '[%(asctime)s][HYDRA] %(message)s'
handlers:
  console:
    class: mgmpc.jobs.progress.TqdmHandler
    formatter: simple
    stream: ext://sys.stdout
root:
  level: INFO
  handlers: [console]
disable_existing_loggers: false
