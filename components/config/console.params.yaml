# rehab-console parameters (docs/CONSOLE.md). Override with --param NAME=VALUE.
console:
  ros__parameters:
    dds:
      domain_id: 0
      participant_profile: rehab_loopback   # rehab_lan / rehab_lan_ds across hosts (docs/DEPLOYMENT.md)
      interfaces: ""                        # this host's rig-network IPv4 addresses, comma-separated (allow-list)
      discovery_servers: ""                 # rehab_lan_ds: IPv4:port;IPv4:port of discovery servers 0, 1, ...
      secure_dir: ""                        # DDS-Security keys (rehab keys init, docs/DEPLOYMENT.md); --secure DIR; empty: plain
      identity: ""                          # the identity of secure_dir to run as; empty: the node's own name (console)
    lifecycle:
      autostart: true
    diagnostics:
      period_s: 1.0
    listen:
      address: 127.0.0.1    # --address; 0.0.0.0 serves every interface (the page's control then needs the token)
      port: 8765            # --port; the Foxglove WebSocket default; 0: any free port (printed on stdout)
    operator_token: ""      # --token: what rearm, session and lifecycle actions need; empty: they are refused
                            # (the E-stop never needs it). Set it here or per run; it is never logged
    web_root: ""            # --web-root: the page's files; empty: components/console/web of this build
    page_rate_hz: 30.0      # frames per second to the operator page (the streams are thinned to it)
    client_queue_frames: 64 # per client: frames waiting for a slow client; beyond, the oldest are dropped
    client_buffer_bytes: 262144  # per client: bytes handed to its socket and not yet sent (half of it is the
                                 # kernel's send buffer); beyond, frames wait in the queue above
