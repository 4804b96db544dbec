# apps/: command-line tools and the robot app; they use the runtime's public API only.
add_subdirectory(run)
add_subdirectory(robot)
