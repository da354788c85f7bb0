# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Draw docs/speed_advice.png and print its numbers: the sedan over a speed hump, at constant
speed and following the speed advice (python docs/speed_advice_figure.py, about 30 s).
"""

from pathlib import Path

from active_suspension.metrics import weight_signal
from active_suspension.metrics.advice import AdviceConfig, SpeedAdvisor
from active_suspension.metrics.summary import comfort_acceleration
from active_suspension.road.profiles import Haversine
from active_suspension.scenario import load_scenario
from active_suspension.sim.drive import drive
from active_suspension.sim.offline import run_setup
import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
START, AMPLITUDE, LENGTH, TOP = 40.0, 0.075, 3.7, 12.0


def main():
    setup = run_setup(load_scenario(HERE.parent / 'config' / 'sedan_bump.yaml'))
    plant = setup.plant
    advisor = SpeedAdvisor(plant, AdviceConfig(min_speed=2.0, max_speed=TOP, lookback=4.0))
    hump = Haversine(AMPLITUDE, LENGTH, START)
    options = {'preview_range': 30.0, 'accel_limit': 3.0, 'advice_period': 0.2}
    steady = drive(plant, setup.loop, hump, 7.0, TOP, **options)
    follow = drive(plant, setup.loop, hump, 16.0, TOP, advisor=advisor, **options)
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name, run, style in (('constant 12 m/s', steady, '--'), ('following the advice',
                                                                   follow, '-')):
        c = run.columns
        top.plot(c['distance'], c['speed'], style, label=f'speed, {name}')
        t, accel, _ = comfort_acceleration(c)
        weighted = weight_signal('Wk', accel, 1.0 / plant.dt)
        middle = 0.5 * (c['distance'][:-1] + c['distance'][1:])
        bottom.plot(middle, weighted, style, label=f'{name}: peak {np.max(np.abs(weighted)):.2f}')
        print(name, 'peak weighted %.3f m/s^2, MTVV %.3f, a_w %.3f' % (
            run.summary['comfort']['peak'], run.summary['comfort']['mtvv'],
            run.summary['comfort']['a_w']))
    top.step(follow.advice_distance, follow.advice_speed, where='post', color='k', lw=0.8,
             label='advice (front axle position)')
    road = np.linspace(0.0, follow.columns['distance'][-1], 2000)
    hump_axis = top.twinx()
    hump_axis.fill_between(road, hump.height(road) * 1e3, color='0.85', zorder=0)
    hump_axis.set_ylabel('road height [mm]')
    hump_axis.set_ylim(0, 4 * AMPLITUDE * 1e3)
    top.set_zorder(hump_axis.get_zorder() + 1)
    top.patch.set_visible(False)
    top.set_ylabel('speed [m/s]')
    top.legend(loc='lower left', fontsize=8)
    top.set_title('Sedan over a 75 mm x 3.7 m hump at 40 m: speed advice (limit 0.315 m/s$^2$)')
    bottom.set_ylabel('Wk-weighted acceleration [m/s$^2$]')
    bottom.set_xlabel('distance of the front axle [m]')
    bottom.legend(loc='lower left', fontsize=8)
    bottom.set_xlim(0.0, 80.0)
    figure.tight_layout()
    figure.savefig(HERE / 'speed_advice.png', dpi=110)
    for where in (5.0, 20.0, 30.0, 38.0, 44.0, 50.0, 60.0):
        k = int(np.searchsorted(follow.advice_distance, where))
        print(f'front axle at {follow.advice_distance[k]:.1f} m: advice '
              f'{follow.advice_speed[k]:.1f} m/s, speed {follow.columns["speed"][int(round(follow.advice_t[k] / plant.dt))]:.2f}')


if __name__ == '__main__':
    main()
