"""Bus plumbing shared by every service: config, session, RPC server, publishers, run loop."""
