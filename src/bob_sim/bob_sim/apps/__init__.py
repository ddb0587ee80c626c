"""The apps, each defined once as data; the runner (./bob launch), the launch files' support, the
demo."""
