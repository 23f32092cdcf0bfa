# Logging configuration handed to pyswarms (its documented LOG_CFG hook) when cpm3prc
# imports it: pyswarms' default configuration would write ./report.log in the user's
# working directory and attach handlers at import time.  Keep its loggers quiet instead.
version: 1
disable_existing_loggers: false
handlers:
  null:
    class: logging.NullHandler
loggers:
  pyswarms:
    handlers: [null]
    propagate: false
