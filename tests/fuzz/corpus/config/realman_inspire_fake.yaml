# omni-robot on the real-robot drivers, pointed at the fake devices: the Realman arm (JSON
# over TCP) and the Inspire hand (framed RS485 protocol on a pseudo-terminal) served by
# omni-fake-devices (tests/robot/fakes/fake_devices_main.cpp):
#
#   build/bin/omni-fake-devices &      # 127.0.0.1:18080 and /tmp/omni-fake-inspire
#   build/bin/omni-robot run --config apps/robot/configs/realman_inspire_fake.yaml --duration 10 --output-dir runs/fake
#
# Other addresses: omni-fake-devices --realman-port N --inspire-link PATH, and the same values
# here or on the command line (--set robot.limbs[0].port=N, --set robot.limbs[1].device=PATH).
# For the real robot change host/port/device only (192.168.1.18:8080, /dev/ttyUSB0 or a
# /dev/serial/by-id path). Everything else (the synthetic cameras, driven by the state the
# drivers read; the policy; rates; safety) comes from sim.yaml.

extends: sim.yaml

robot:
  limbs:
    - driver: realman         # drivers/realman_arm.h: JSON over TCP, movej_canfd streaming
      name: right_arm
      host: 127.0.0.1         # the real controller: 192.168.1.18
      port: 18080             # the real controller: 8080
      dof: 7                  # RM75
      max_step_deg: 10        # the controller's limit between two movej_canfd frames
      max_speed_deg_s: 180    # and per second; the driver clamps to both
      follow: true            # movej_canfd high-follow mode
      reply_timeout_s: 0.05   # get_current_arm_state round trip
      connect_timeout_s: 0.5
      realtime_push: {enabled: false, port: 8089, cycle_ms: 5}   # UDP state push instead of polling
      reconnect_initial_s: 0.1
      reconnect_max_s: 2.0
      limits:                 # radians, as sim.yaml
        lower: [-2.9, -1.5, -2.9, -0.1, -2.9, -2.9, -2.9]
        upper: [ 2.9,  2.0,  2.9,  2.7,  2.9,  2.9,  2.9]
        max_step: 0.03        # below the driver's 180 deg/s * 10 ms = 0.0314 rad
        max_velocity: 1.5
        max_acceleration: 8.0
    - driver: inspire         # drivers/inspire_hand.h: RS485 framed registers, 115200 8N1
      name: right_hand
      device: /tmp/omni-fake-inspire   # the real hand: /dev/ttyUSB0
      baud: 115200
      hand_id: 1
      reply_timeout_s: 0.05
      speed: 1000             # SPEED_SET written at connect (0..1000)
      force: 500              # FORCE_SET written at connect (0..1000)
      limits:                 # normalized: 0 open ... 1 closed
        lower: [0, 0, 0, 0, 0, 0]
        upper: [1, 1, 1, 1, 1, 1]
        max_step: 0.05
        max_velocity: 1.5
        max_acceleration: 10.0
