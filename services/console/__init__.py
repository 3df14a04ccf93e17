"""The browser console: the Kinect's view with perception's boxes and the language's
names, a conversation with the language service, the planner's and the collection's
progress (``python -m services.console``)."""
