"""The bus tools, YARP's and ROS's verbs over Zenoh: list, ping, wait, read, write, rpc,
get, ports, ask (``verbs``), the rate meter (``hz``), graph and top (``introspect``),
recording and replay to MCAP (``record``, ``bag``) and the 3-D view (``view``)."""
