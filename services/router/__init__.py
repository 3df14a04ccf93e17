"""The Zenoh router: the bus every other service connects to."""
