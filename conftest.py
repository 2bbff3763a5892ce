"""Repository-wide pytest set-up: the ROS 2 test fixtures for every test in the repo."""

pytest_plugins = ["tests.rosfixtures", "pytester"]
