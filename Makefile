# Bob: the two commands a newcomer needs. Each sets up whatever is missing first
# (a project-local ROS 2 Kilted environment from wheels and a colcon build).
.PHONY: demo test setup clean

demo: setup
	./bob demo

test: setup
	./tools/run_tests.sh

setup:
	./tools/setup.sh

clean:
	rm -rf build install log runs .pytest_cache
