# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
What every test gets: its kind as a marker, and the fixtures of the multi-process tests.

Kinds (markers registered in pytest.ini; ``make test PYTEST_ARGS='-m unit'`` runs one):

* ``unit``: plain Python, no ROS graph (no rclpy init, no node process; a test may run the
  plain-Python ``suspension`` command);
* ``protocol``: the step protocol over the in-process simulated bus (simulated_graph.py);
* ``graph``: real nodes over DDS, what only DDS can show (processes, QoS, discovery,
  signals, bags);
* ``packaging``: the package as it is shipped: colcon build and ``ros2 run``, package.xml,
  the launch file, linters, the layering of modules and tests, README and docs.

:data:`KINDS` gives every test module its kind, in this one place; test_layout.py fails when
a test module has none. ``slow`` (multi-second tests) stays a marker of its own, set by the
modules.

Fixtures: ``domain_id``, a ROS_DOMAIN_ID private to the test; ``launcher``, starts
executables as ``ros2 run`` would and stops every one of them when the test ends, pass or
fail; ``probe`` (also ``graph``), the test's own rclpy node on that domain, shut down at
the end.

"""

import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile

from active_suspension.control.gain_cache import CACHE_VARIABLE
import pytest
from ros_process import GraphProbe, private_domain_id, ProcessLauncher

#: Every test module (without ``.py``), by kind.
KINDS = {
    'unit': (
        'test_active_laws', 'test_active_offline', 'test_batch', 'test_batch_kernel',
        'test_drive_advice',
        'test_fault_messages', 'test_gain_cache', 'test_metrics', 'test_metrics_summary',
        'test_metrics_weighting', 'test_netlists', 'test_network_eigen',
        'test_network_energy', 'test_network_equivalence', 'test_network_errors',
        'test_observer', 'test_paper_quantities', 'test_perception', 'test_physical_limits',
        'test_preview_cloud', 'test_repair', 'test_report', 'test_ride_monitor',
        'test_road_exact', 'test_road_iso8608', 'test_road_profiles', 'test_simulate_cli',
        'test_speed_advice', 'test_study', 'test_study_cluster', 'test_study_spec'),
    'protocol': ('test_cdr', 'test_plant_memory', 'test_protocol_graph', 'test_protocol_plant',
                 'test_protocol_publishers', 'test_protocol_step', 'test_ride_monitor_node'),
    'graph': (
        'test_contract', 'test_executor', 'test_fault_config', 'test_fault_containment',
        'test_fault_inputs_graph', 'test_fault_plant', 'test_fault_stall', 'test_graph_domain',
        'test_fault_transport', 'test_graph_bringup', 'test_graph_lockstep', 'test_lifecycle',
        'test_graph_realtime', 'test_graph_runtime', 'test_node_shutdown',
        'test_parameter_changes', 'test_recorder', 'test_recorder_kill',
        'test_graph_composed', 'test_real_car', 'test_road_preview_node',
        'test_road_profile_node', 'test_scenario_keys', 'test_graph_perception'),
    'packaging': (
        'test_colcon_build', 'test_copyright', 'test_first_hour', 'test_flake8',
        'test_launch_file',
        'test_layers', 'test_layout', 'test_package_xml', 'test_pep257', 'test_readme',
        'test_ros2_run'),
}
#: The kind of each test module.
KIND_OF = {module: kind for kind, modules in KINDS.items() for module in modules}


#: ``SUSPENSION_TESTS``: ``realtime`` selects only the tests marked realtime (graphs on the
#: wall clock, whose result depends on the CPU they get), ``others`` all but those; unset,
#: every test. ``make test`` runs the others on pytest-xdist, then the realtime ones alone.
SELECTION = os.environ.get('SUSPENSION_TESTS', '')
#: What the source of a test module holds when it has a realtime test (``@pytest.mark.realtime``
#: or ``pytestmark = pytest.mark.realtime``). With ``SUSPENSION_TESTS=realtime`` only those
#: modules are collected: importing all the others (hypothesis, the simulator, rosbags,
#: matplotlib) took 5-7 s of the realtime part, which runs alone. Every other run checks
#: that each realtime test's module holds it (:func:`pytest_collection_modifyitems`), so no
#: realtime test is left out of both parts of ``make test``.
REALTIME_MARK = 'mark.realtime'


#: The gain cache directory this run made (the first process of the run makes it, its
#: workers and node processes inherit the variable): a run reads no gain an earlier one kept.
_MADE_CACHE = []
#: The scenarios whose observer gains many tests and node processes need (the sedans' take
#: seconds of CPU each): computed into the run's cache at the start, at the lowest CPU
#: priority, by :data:`WARM_UP`. A test that needs one before it is there computes it
#: itself, as without the warm-up; the gain read back is the one the same code computes
#: from the same model (the cache's key), so no test sees another number.
WARMED = ('sedan_iso_c', 'sedan_bump', 'sedan_lift_off', 'paper_bump')
#: The warm-up: each scenario's estimator built as the simulator and the nodes build it.
WARM_UP = """
import sys
from active_suspension.scenario import load_scenario
from active_suspension.sim.closed_loop import EstimatorCore
from active_suspension.sim.offline import run_setup
for path in sys.argv[1:]:
    for method in ('observer', 'direct'):
        setup = run_setup(load_scenario(path), {'bump_estimator': {'method': method}})
        EstimatorCore(setup.plant, setup.loop)
"""
_WARMING = []


def pytest_configure(config):
    """Give the run a filter-gain cache of its own, shared by all its processes."""
    if CACHE_VARIABLE not in os.environ:
        os.environ[CACHE_VARIABLE] = tempfile.mkdtemp(prefix='active_suspension_gains_')
        _MADE_CACHE.append(os.environ[CACHE_VARIABLE])
        # not beside the realtime tests, whose results depend on the CPU they get
        if SELECTION != 'realtime':
            configs = Path(__file__).resolve().parents[1] / 'config'
            _WARMING.append(subprocess.Popen(
                [sys.executable, '-c', WARM_UP,
                 *(str(configs / f'{name}.yaml') for name in WARMED)],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL, preexec_fn=lambda: os.nice(19)))


def pytest_unconfigure(config):
    """Stop the gain warm-up if it still runs; remove the run's gain cache."""
    for process in _WARMING:
        process.kill()
        process.wait()
    for directory in _MADE_CACHE:
        shutil.rmtree(directory, ignore_errors=True)


def _marks_realtime(path):
    return REALTIME_MARK in Path(path).read_text(errors='replace')


def pytest_ignore_collect(collection_path, config):
    """With ``SUSPENSION_TESTS=realtime``, skip the test modules that have no realtime test."""
    if SELECTION == 'realtime' and collection_path.suffix == '.py' and \
            collection_path.name.startswith('test_') and not _marks_realtime(collection_path):
        return True
    return None


def pytest_collection_modifyitems(config, items):
    """Mark every test with the kind of its module; keep the SUSPENSION_TESTS selection."""
    for item in items:
        kind = KIND_OF.get(item.path.stem)
        if kind is not None:
            item.add_marker(getattr(pytest.mark, kind))
    if SELECTION not in ('', 'realtime', 'others'):
        raise pytest.UsageError(f'SUSPENSION_TESTS={SELECTION!r}: use realtime or others')
    unseen = sorted({item.path.name for item in items
                     if item.get_closest_marker('realtime') is not None
                     and not _marks_realtime(item.path)})
    if unseen:
        raise pytest.UsageError(
            f'realtime tests in {", ".join(unseen)}, whose source does not hold '
            f'{REALTIME_MARK!r}: SUSPENSION_TESTS=realtime would not collect them')
    if SELECTION:
        keep = [item for item in items
                if (item.get_closest_marker('realtime') is not None) == (SELECTION == 'realtime')]
        config.hook.pytest_deselected(items=[item for item in items if item not in keep])
        items[:] = keep


@pytest.fixture
def domain_id():
    return private_domain_id()


@pytest.fixture
def launcher(request, tmp_path, domain_id):
    launcher = ProcessLauncher(tmp_path, domain_id)
    request.addfinalizer(launcher.stop_all)
    return launcher


@pytest.fixture
def probe(request, domain_id):
    probe = GraphProbe(domain_id)
    request.addfinalizer(probe.shutdown)
    return probe


@pytest.fixture
def graph(probe):
    return probe
