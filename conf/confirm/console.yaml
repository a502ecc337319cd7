# The human's green light: Execute or Reject on the operator console, a page in the browser
# (python -m lfd stage=online confirm=console; the terminal prints its URL with a one-time token).
# A preview predicted to fail is a red row, and Execute then takes a second click (Execute anyway).
mode: console
timeout_s: null  # seconds to wait for a click; none in time: rejected (null: wait)
host: 127.0.0.1  # where the console listens; another address exposes it beyond this machine
port: 0  # 0: a free port
open_browser: auto  # auto: open the page when a display exists; true or false
