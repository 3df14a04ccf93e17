# The one description of the stack. `docker compose up` runs it in containers;
# `afford up` runs the same services as local processes (no Docker engine needed).
# Every service runs `python -m services.<name>` from one image, on the host network,
# so all traffic stays on loopback and the same endpoints work in both modes.
# Services labelled afford.worker make up one simulator worker: `afford up --workers N`
# runs N copies of each, as instances w1..wN (AFFORD_INSTANCE), found by liveliness.
# In Docker: AFFORD_INSTANCE=auto docker-compose up --scale simulator=N --scale kinect=N
# --scale calibration=N --scale perception=N (replicas name and pair themselves:
# services/common/instance.py).

x-service: &service
  image: afford:latest
  build:
    context: .
    args:
      BASE_IMAGE: ${AFFORD_BASE_IMAGE:-python:3.11-slim}
  network_mode: host
  restart: on-failure
  environment: &env
    AFFORD_ROUTER: ${AFFORD_ROUTER:-tcp/127.0.0.1:7447}
    AFFORD_ROBOT: ${AFFORD_ROBOT:-icub}
    AFFORD_LOG_LEVEL: ${AFFORD_LOG_LEVEL:-INFO}
    AFFORD_DATA_DIR: /data
  volumes:
    - ${AFFORD_DATA_DIR:-./data}:/data

services:
  router:
    <<: *service
    command: ["python", "-m", "services.router"]
    environment:
      <<: *env
      AFFORD_ROUTER_LISTEN: ${AFFORD_ROUTER_LISTEN:-tcp/127.0.0.1:7447}
    healthcheck:
      test: ["CMD", "afford", "wait", "router", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 2s

  simulator:
    <<: *service
    labels:
      afford.worker: "true"
    command: ["python", "-m", "services.simulator"]
    environment:
      <<: *env
      AFFORD_SEED: ${AFFORD_SEED:-0}
      AFFORD_ENGINE: ${AFFORD_ENGINE:-pybullet}  # the physics engine: pybullet or mujoco
      AFFORD_INSTANCE: ${AFFORD_INSTANCE:-}
    depends_on:
      router:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "afford", "wait", "simulator", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 5s

  kinect:
    <<: *service
    labels:
      afford.worker: "true"
    command: ["python", "-m", "services.kinect"]
    environment:
      <<: *env
      AFFORD_INSTANCE: ${AFFORD_INSTANCE:-}
    depends_on:
      simulator:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "afford", "wait", "kinect", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 5s

  calibration:
    <<: *service
    labels:
      afford.worker: "true"
    command: ["python", "-m", "services.calibration"]
    environment:
      <<: *env
      AFFORD_INSTANCE: ${AFFORD_INSTANCE:-}
    depends_on:
      kinect:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "afford", "wait", "calibration", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 5s

  perception:
    <<: *service
    labels:
      afford.worker: "true"
    command: ["python", "-m", "services.perception"]
    environment:
      <<: *env
      OMP_NUM_THREADS: "1"
      AFFORD_INSTANCE: ${AFFORD_INSTANCE:-}
    depends_on:
      calibration:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "afford", "wait", "perception", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 5s

  affordance:
    <<: *service
    command: ["python", "-m", "services.affordance"]
    depends_on:
      router:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "afford", "wait", "affordance", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 5s

  concept:
    <<: *service
    command: ["python", "-m", "services.concept"]
    depends_on:
      affordance:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "afford", "wait", "concept", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 5s

  planner:
    <<: *service
    command: ["python", "-m", "services.planner"]
    depends_on:
      concept:
        condition: service_healthy
      perception:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "afford", "wait", "planner", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 5s

  language:
    <<: *service
    command: ["python", "-m", "services.language"]
    depends_on:
      planner:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "afford", "wait", "language", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 5s

  console:
    <<: *service
    command: ["python", "-m", "services.console"]
    environment:
      <<: *env
      AFFORD_CONSOLE_LISTEN: ${AFFORD_CONSOLE_LISTEN:-127.0.0.1:8750}
      AFFORD_CONSOLE_TOKEN: ${AFFORD_CONSOLE_TOKEN:-}
    depends_on:
      language:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "afford", "wait", "console", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 5
      start_period: 5s
