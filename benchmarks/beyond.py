"""Delay compensation on experiment 5: 22 ms and 60 ms delay, with and without it.

Also with the two sampled-data options (the APF gain limit, control.sampled.sampled_gain_factor,
and the mean theta_a rate, control.sampled.SampledThetaARate), alone and with the
compensation. Each row is the mean over 10 frame-loss realisations
(drive seeds 1-10); min clearance is the worst of the 10.

Prints a table and writes benchmarks/results/beyond.json: min clearance, peak ||w||, chattering
(sign changes of u1 per second, total variation of the wheel commands), RMS tracking
error outside D and final error. Run: python -m benchmarks.beyond
"""

from __future__ import annotations

from benchmarks.stamped import CONFIG, result_path, write_stamped
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.evaluation.seeds import mean_over_seeds, OPTION_KEYS, with_delay_options

KEYS = OPTION_KEYS


def run(delay: float, compensate: bool, limit: bool = False, rate: bool = False) -> dict:
    """Return the measures of experiment 5 with these options, over drive seeds 1-10."""
    base = load_experiment(CONFIG / 'experiment5.yaml')
    return mean_over_seeds(with_delay_options(base, delay, compensate, limit, rate))


def label(delay: float, compensate: bool, limit: bool, rate: bool) -> str:
    """Return a row name such as '60 ms, compensation + sampled theta_a rate'."""
    parts = [name for name, on in (('compensation', compensate), ('sampled-data limit', limit),
                                   ('sampled theta_a rate', rate)) if on]
    return f'{int(delay * 1000)} ms, ' + (' + '.join(parts) if parts else "the paper's law")


def main() -> None:
    variants = [  # (delay, compensation, sampled-data limit, sampled theta_a rate)
        (0.022, False, False, False), (0.022, True, False, False),
        (0.06, False, False, False), (0.06, True, False, False),
        (0.022, False, True, False), (0.06, True, True, False),
        (0.022, False, False, True), (0.06, True, False, True)]
    rows = {label(*v): run(*v) for v in variants}
    print(f'{"run":<52}' + ''.join(f'{k:>24}' for k in KEYS))
    for name, row in rows.items():
        print(f'{name:<52}' + ''.join(f'{row[k]:>24.4g}' for k in KEYS))
    write_stamped(result_path('beyond'), {'rows': rows, 'seeds': '1-10',
                                          'experiment': 'config/experiment5.yaml'})


if __name__ == '__main__':
    main()
