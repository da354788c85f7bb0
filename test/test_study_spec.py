# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A study's specification: what varies, its points, and what is refused before anything runs.

The refusals go through ``suspension study`` in this process (``main``): one line on
standard error naming the key and the problem, exit code 2, and no study directory.

"""

from pathlib import Path

from active_suspension.cli.main import main
from active_suspension.scenario import load_scenario
from active_suspension.study.spec import (assignments, build_points, load, load_study_file,
                                          make_spec, point_key, StudyError, variation)
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / 'config' / 'paper_bump.yaml'


def _study(tmp_path, *vary, scenario=PAPER, extra=()):
    return ['study', str(scenario), *(f'--vary={v}' for v in vary), '--out',
            str(tmp_path / 'study'), '--workers', '0', '--no-progress', *extra]


def _text(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


REFUSED = [
    ('unknown-key', lambda t: _study(t, 'road_profile.sped=10'),
     ['road_profile.sped', 'unknown parameter', 'did you mean speed']),
    ('unknown-node', lambda t: _study(t, 'road.speed=10'), ['road.speed', 'unknown node']),
    ('no-node', lambda t: _study(t, 'speed=10'), ['speed', 'expected NODE.PARAMETER']),
    ('no-equals', lambda t: _study(t, 'road_profile.speed'), ['expected NODE.KEY=VALUES']),
    ('wrong-type', lambda t: _study(t, 'road_profile.speed=10,fast'),
     ['road_profile.speed', "expected a number, got 'fast'"]),
    ('wrong-type-int', lambda t: _study(t, 'road_profile.iso8608.seed=1.5'),
     ['road_profile.iso8608.seed', 'expected an integer']),
    ('out-of-range', lambda t: _study(t, 'road_profile.speed=10:200:50'),
     ['road_profile.speed', '110 is above the maximum 100']),
    ('empty-grid', lambda t: _study(t, 'road_profile.speed=30:10:5'),
     ['road_profile.speed', 'empty grid']),
    ('empty-list', lambda t: _study(t, 'road_profile.speed='),
     ['road_profile.speed', 'empty grid']),
    ('empty-integers', lambda t: _study(t, 'road_profile.iso8608.seed=5..1'),
     ['road_profile.iso8608.seed', 'empty grid']),
    ('bad-step', lambda t: _study(t, 'road_profile.speed=1:2:0'),
     ['road_profile.speed', 'step must be positive']),
    ('unknown-law', lambda t: _study(t, 'suspension_controller.law=passive,magic'),
     ['suspension_controller.law', "'magic' is not one of", 'skyhook']),
    ('twice', lambda t: _study(t, 'road_profile.speed=1', 'road_profile.speed=2'),
     ['road_profile.speed', 'given twice']),
    ('interval-without-sample', lambda t: _study(t, 'road_profile.speed=5:15'),
     ['road_profile.speed=5:15', '--sample']),
    ('sample-without-interval', lambda t: _study(t, 'road_profile.speed=5', extra=(
        '--sample', '8')), ['nothing to sample']),
    ('delay-not-whole-steps', lambda t: _study(t, 'suspension_plant.sensor_delay=0.001,0.0015'),
     ['sensor_delay=0.0015', 'not a whole number of steps']),
    ('sections-disagree', lambda t: _study(t, 'road_profile.wheelbase=3.0'),
     ['road_profile.wheelbase=3.0', 'differs from']),
    ('scenario-missing', lambda t: _study(t, 'road_profile.speed=5', scenario=t / 'nope.yaml'),
     ['nope.yaml', 'cannot read the scenario file']),
    ('scenario-not-yaml', lambda t: _study(t, 'road_profile.speed=5', scenario=_text(
        t, 'bad.yaml', 'road_profile: [\n')), ['bad.yaml', 'not valid YAML']),
    ('scenario-bad-value', lambda t: _study(t, 'road_profile.speed=5', scenario=_text(
        t, 'bad.yaml', 'suspension_plant:\n  ros__parameters:\n    duration: -1.0\n')),
     ['bad.yaml', 'suspension_plant.duration', 'below the minimum']),
    ('study-file-key', lambda t: ['study', '--study', str(_text(
        t, 's.yaml', f'scenario: {PAPER}\nvarry: {{}}\n')), '--out', str(t / 'study')],
     ['s.yaml', 'varry', 'unknown key']),
    ('study-file-value', lambda t: ['study', '--study', str(_text(
        t, 's.yaml', f'scenario: {PAPER}\nvary:\n  road_profile:\n    speed: [5, -500]\n')),
        '--out', str(t / 'study')], ['road_profile.speed', '-500 is below the minimum']),
    ('no-scenario', lambda t: ['study', '--vary', 'road_profile.speed=5', '--out',
                               str(t / 'study')], ['no scenario file']),
]


@pytest.mark.parametrize('build, words', [case[1:] for case in REFUSED],
                         ids=[case[0] for case in REFUSED])
def test_a_bad_study_is_refused_with_one_line_before_anything_runs(tmp_path, capsys, build,
                                                                   words):
    code = main(build(tmp_path))
    captured = capsys.readouterr()
    assert code == 2, captured
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in captured.err, captured.err
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert not (tmp_path / 'study').exists()


def test_values_are_written_as_lists_ranges_and_integer_ranges():
    assert variation('road_profile.speed', '10:30:5').values == (10.0, 15.0, 20.0, 25.0, 30.0)
    assert variation('road_profile.speed', '10:29:5').values[-1] == 25.0     # 29 is off grid
    assert variation('road_profile.speed', '0:0.3:0.1').values == (0.0, 0.1, 0.2, 0.3)
    assert variation('road_profile.iso8608.seed', '0..3').values == (0, 1, 2, 3)
    assert variation('suspension_controller.law', 'passive, lqr').values == ('passive', 'lqr')
    assert variation('suspension_controller.active', 'true,false').values == (True, False)
    assert variation('suspension_plant.duration', '1e-3').values == (0.001,)
    assert variation('road_profile.speed', [10, 20.5]).values == (10.0, 20.5)
    assert variation('road_profile.speed', '5:15').interval == (5.0, 15.0)


def test_a_study_file_reads_ranges_as_written(tmp_path):
    path = _text(tmp_path, 'study.yaml', 'scenario: paper.yaml\nvary:\n'
                 '  road_profile.speed: 10:30:5\n  suspension_plant:\n    duration: 1e-3\n'
                 '    sensors: {seed: 0..2}\nsample: {count: 4, method: random, seed: 3}\n')
    study = load_study_file(path)
    assert study['scenario'] == tmp_path / 'paper.yaml'
    assert study['vary'] == {'road_profile.speed': '10:30:5',         # not YAML 1.1's 37805
                             'suspension_plant.duration': 0.001,
                             'suspension_plant.sensors.seed': '0..2'}
    assert (study['sample'], study['sampler'], study['seed']) == (4, 'random', 3)


def test_the_grid_is_full_factorial_the_first_key_slowest():
    spec = make_spec(PAPER, [('suspension_controller.law', 'passive,skyhook'),
                             ('road_profile.speed', '5,10,15')])
    points = assignments(spec)
    assert len(points) == 6
    assert points[0] == {'suspension_controller.law': 'passive', 'road_profile.speed': 5.0}
    assert points[1]['road_profile.speed'] == 10.0 and points[3]['suspension_controller.law'] \
        == 'skyhook'


@pytest.mark.parametrize('sampler', ['sobol', 'random'])
def test_samples_are_seeded_in_their_intervals_and_crossed_with_the_grid(sampler):
    def sampled(seed):
        spec = make_spec(PAPER, [('suspension_controller.law', 'skyhook,lqr'),
                                 ('suspension_controller.skyhook.damping', '1000:5000'),
                                 ('suspension_plant.sensors.seed', '0:9')],
                         sample=16, sampler=sampler, seed=seed)
        return assignments(spec)
    points = sampled(1)
    assert len(points) == 32 and points == sampled(1) and points != sampled(2)
    damping = np.array([p['suspension_controller.skyhook.damping'] for p in points])
    seeds = {p['suspension_plant.sensors.seed'] for p in points}
    assert np.all((damping >= 1000) & (damping <= 5000)) and len(set(damping)) == 16
    assert seeds <= set(range(10)) and all(isinstance(s, int) for s in seeds)
    assert [p['suspension_controller.skyhook.damping'] for p in points[:16]] == \
        [p['suspension_controller.skyhook.damping'] for p in points[16:]]
    if sampler == 'sobol':       # a Sobol set of 16 puts one point in each sixteenth
        bins = np.floor((damping[:16] - 1000) / 4000 * 16)
        assert sorted(bins) == list(range(16))


def test_a_points_key_is_its_full_scenario_and_mode(tmp_path):
    scenario = load_scenario(PAPER)
    points = build_points(scenario, [{'road_profile.speed': 10}, {'road_profile.speed': 10.0},
                                     {'road_profile.speed': 11.0},
                                     {'suspension_controller.law': 'passive'},
                                     {'suspension_controller.active': False}])
    keys = [p.key for p in points]
    assert keys[0] == keys[1]               # the file's speed, as an int or a float
    assert len(set(keys[1:])) == 4
    assert [p.mode for p in points] == ['active'] * 3 + ['passive'] * 2
    assert points[3].values == {'road_profile.speed': 10.0, 'suspension_controller.law':
                                'passive', 'suspension_controller.active': True}
    copy = tmp_path / 'paper.yaml'
    copy.write_text(PAPER.read_text().replace('speed: 10.0', 'speed: 11.0'))
    moved = build_points(load_scenario(copy), [{}])[0]
    assert moved.key == keys[2]             # the same scenario, whichever file says it
    assert point_key({'a': {'x': 1.0}}, 'active') != point_key({'a': {'x': 1.0}}, 'passive')


def test_load_checks_every_point(tmp_path):
    spec = make_spec(PAPER, [('suspension_plant.rate_hz', '2000,1000'),
                             ('suspension_plant.actuator_delay', '0.002,0.0025')])
    with pytest.raises(StudyError, match=r'rate_hz=1000.0, suspension_plant.actuator_delay='
                       r'0.0025: .*actuator_delay: 0.0025 s is not a whole number of steps'):
        load(spec)


def test_a_value_is_checked_whatever_point_came_before():
    scenario = load_scenario(PAPER)
    with pytest.raises(StudyError, match='active=1: .*expected true or false, got 1'):
        build_points(scenario, [{'suspension_controller.active': True},
                                {'suspension_controller.active': 1}])      # True == 1
