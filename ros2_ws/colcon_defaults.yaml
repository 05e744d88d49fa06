# colcon defaults for this workspace (make sets COLCON_DEFAULTS_FILE to this file;
# on the rig PC: `export COLCON_DEFAULTS_FILE=$PWD/colcon_defaults.yaml` in ros2_ws).
build:
  base-paths: ["../src"]
  build-base: build
  install-base: install
  event-handlers: ["console_cohesion-", "summary+", "desktop_notification-"]
test:
  base-paths: ["../src"]
  build-base: build
  install-base: install
