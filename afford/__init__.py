"""The afford command line: the local launcher and the YARP-like bus tools."""
