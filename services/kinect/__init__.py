"""The Kinect v1 emulator: renders the simulator's scene as depth and RGB frames."""
