# One image for every service; compose.yaml picks the command.
# BASE_IMAGE: python:3.11-slim by default; where no registry is reachable, a Debian
# bookworm base made locally (debootstrap + docker import) with python3.11 installed:
# deploy/docker-build.sh does that, the wheelhouse and the build.
# WHEELHOUSE: a folder of wheels built on the host (pip wheel -w wheelhouse .); when it
# holds wheels, pip installs from it alone (--no-index), the way an offline lab would.
ARG BASE_IMAGE=python:3.11-slim
FROM ${BASE_IMAGE}

ARG WHEELHOUSE=wheelhouse
ENV PYTHONUNBUFFERED=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    AFFORD_DATA_DIR=/data

RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libegl1 libgl1 libgl1-mesa-dri libgomp1 libjemalloc2 \
 && rm -rf /var/lib/apt/lists/* \
 && python3 -m venv /opt/venv
# a virtual environment: Debian's own python3 refuses pip installs (PEP 668)
ENV PATH=/opt/venv/bin:$PATH

WORKDIR /app
COPY ${WHEELHOUSE}/ /wheelhouse/
COPY pyproject.toml README.md constraints.txt ./
COPY bus_schema ./bus_schema
COPY core ./core
COPY services ./services
COPY sim ./sim
COPY afford ./afford
COPY compose.yaml ./
RUN if ls /wheelhouse/*.whl >/dev/null 2>&1; then \
      pip install --no-index --find-links /wheelhouse -c constraints.txt . ; \
    else \
      pip install -c constraints.txt . ; \
    fi \
 && rm -rf /wheelhouse /root/.cache
VOLUME /data
CMD ["python", "-m", "services.router"]
