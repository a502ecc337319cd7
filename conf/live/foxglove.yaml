# live=foxglove: the running flow streamed to Foxglove over foxglove-sdk's WebSocket server (pip install 'lfd[live]');
# in Foxglove: Open connection > Foxglove WebSocket > the printed ws:// address
name: foxglove
host: 127.0.0.1           # 0.0.0.0 to let other machines connect
port: 8765                # 0: any free port (printed)
