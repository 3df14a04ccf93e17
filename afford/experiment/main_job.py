"""The main job (``afford run``, ``./scripts/run``): bring the stack up, collect the
experiment and the tool pushes, train and evaluate the affordance predictors, learn the
concepts, classify the novel objects, write the report and take the stack down."""

from __future__ import annotations

import dataclasses
import os
import sys

from afford.experiment import learn, novel
from afford.experiment.collect import CollectSettings, cmd_collect
from afford.report.build import cmd_report
from afford.stack import local
from afford.stack.launcher import LauncherConfig
from bus_schema.affordance import UNIFORM_SUFFIX
from services.common.bus import alive_instances, close_session, open_session
from services.common.client import Client

#: what the main job collects: one Kinect frame per snapshot (a second one, averaged, added
#: nothing measurable to Table 4.1 and cost a quarter of the collection's CPU:
#: docs/results.md); the quick preset's 8 objects x 2 placements
PRESET = CollectSettings(seed=0, objects=8, placements=2, frames=1)


@dataclasses.dataclass(frozen=True)
class MainJob:
    """The main job's settings: what ``afford run``'s options and ``./scripts/run`` give."""

    full: bool = True  # the thesis-size set (else the quick preset)
    uniform: bool = False  # also the set on uniform placements, its Table 4.1 in the report
    workers: int = 1

    @classmethod
    def of(cls, full: bool = True, uniform: bool = False, workers: int | None = None):
        """``workers`` as asked, else 2 for the thesis-size set where the machine has the
        cores for them (two workers collect it 1.6x faster on 2 cores), else 1."""
        if workers is None:
            workers = 2 if full and (os.cpu_count() or 1) >= 2 else 1
        return cls(full=full, uniform=uniform, workers=workers)

    def run(self, config: LauncherConfig, compose) -> int:
        code = local.cmd_up(config, compose, [], foreground=False, workers=self.workers)
        try:
            if code == 0:
                code = local.cmd_status(config)
            if code == 0:
                code = self.steps(config)
        except Exception as exc:  # a failed step still takes the stack down
            print(f"afford run: {type(exc).__name__}: {exc}", file=sys.stderr)
            code = 1
        finally:
            code = max(code, local.cmd_down(config))
        return code

    def steps(self, config: LauncherConfig) -> int:
        """The steps on the running stack (each worker is calibrated by the collection);
        with no perception in the stack, only calibrate the Kinect."""
        session = open_session(config.router, shm=False)  # a command: see base_config
        try:
            services = {service for service, _ in alive_instances(session, config.robot)}
            if {"simulator", "perception"} <= services:
                return self._experiment(session, config, services)
            if "calibration" in services:
                print("calibrating the Kinect against the robot's LED markers ...")
                reply = Client(session, config.robot).calibration.calibrate(timeout=120)
                print(f"calibrated: rms {1000 * reply.rms:.1f} mm from {reply.markers} markers")
            return 0
        finally:
            close_session(session, config.close_timeout)

    def _experiment(self, session, config: LauncherConfig, services: set[str]) -> int:
        preset = dataclasses.replace(PRESET, full=self.full)
        code = cmd_collect(session, config, preset)
        if code == 0:  # the pushes with a held tool (thesis 5.1), their own run
            code = cmd_collect(session, config, dataclasses.replace(preset, tools=True))
        if code == 0 and "affordance" in services:
            code = learn.cmd_learn(session, config)
        if code == 0 and "concept" in services:
            code = novel.cmd_novel(session, config)
        if code == 0 and self.uniform:  # Table 4.1 without the placements' margins
            code = cmd_collect(session, config, dataclasses.replace(preset, uniform=True))
            if code == 0 and "affordance" in services:
                run = f"seed0-{'full' if self.full else 'quick'}{UNIFORM_SUFFIX}"
                code = learn.cmd_evaluate(session, config, run)
        if code == 0:
            code = cmd_report(session, config)
        return code
