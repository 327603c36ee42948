"""The parameter schema: the single source of truth for every model setting.

Each setting has a dotted key (``vehicle.speed``), a kind, a default, a unit, an allowed range
and a description. The YAML files in ``config/``, the ROS parameter declarations, the CLI
``--set KEY=VALUE`` keys and the validation messages are all derived from :data:`SCHEMA`.

A transition is switched off by ``transition.stiffness_ratio = 1`` (uniform track); the
position ``transition.position`` is then ignored.

Errors and warnings
-------------------
:class:`ConfigError` (one line: the key, the value, the allowed range) where the model could
not give a meaningful answer: a value outside its range, a time step that moves a transition or
an irregularity over more than one element or under-samples the irregularity, a mesh too short
for the rail's decay length; and, asked by the study whose result is the analysed run
(:func:`check_run`), a run that ends before its analysis window or takes absurdly many steps.
:class:`ConfigWarning` where the input is legal and the run is sound but its result is
probably not what was meant (every counted episode would be class S; a transition that never
enters the mesh): a person may mean it, so it is said, not refused.
"""
from __future__ import annotations

import difflib
import math
import numbers
import re
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import yaml


class ConfigError(ValueError):
    """A configuration value is unknown, of the wrong type or outside its allowed range."""


class ConfigWarning(UserWarning):
    """A legal configuration whose result is probably not what was meant."""


#: Longest text of a key or value quoted in a message: a 10 MB key is shown by its start.
SHOWN_CHARS = 60
#: Largest parameter or schedule file read: such files are a few kB; this keeps a wrong path
#: (a log, /dev/zero) from filling the memory.
MAX_FILE_BYTES = 1 << 20


def clip(text: Any) -> str:
    """``str(text)`` for a one-line message: control characters escaped, cut after
    :data:`SHOWN_CHARS` characters."""
    text = str(text)
    if not text.isprintable():
        text = text.encode('unicode_escape').decode('ascii')
    return text if len(text) <= SHOWN_CHARS else text[:SHOWN_CHARS] + '…'


def shown(value: Any) -> str:
    """``repr(value)`` for a message, cut after :data:`SHOWN_CHARS` characters."""
    return clip(repr(value))


@dataclass(frozen=True)
class Parameter:
    """One model setting.

    ``minimum``/``maximum`` bound numeric values; ``min_inclusive``/``max_inclusive`` state
    whether the bound itself is allowed. A setting with a ``runtime_setter`` (the name of the
    :class:`~rail_mem_sim.model.solver.TrackVehicleModel` method that applies it) may change
    while a simulation runs; all others need a reset.
    """

    name: str
    kind: str                      # "float", "int" or "str"
    default: Any
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    min_inclusive: bool = True
    max_inclusive: bool = True
    choices: tuple[str, ...] = ()
    runtime_setter: str = ''

    @property
    def runtime_mutable(self) -> bool:
        """True when the setting may change while a simulation runs."""
        return bool(self.runtime_setter)

    def range_text(self) -> str:
        """Allowed range as a person reads it, e.g. ``(0, 500] m/s``."""
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.kind == 'segments':
            return (f'a list of {{start_m, stiffness_ratio}}, start_m increasing, stiffness_ratio '
                    f'in {SEGMENT_RATIO.range_text()}')
        lo = '-inf' if self.minimum is None else f'{self.minimum:g}'
        hi = 'inf' if self.maximum is None else f'{self.maximum:g}'
        left = '[' if self.minimum is not None and self.min_inclusive else '('
        right = ']' if self.maximum is not None and self.max_inclusive else ')'
        return f'{left}{lo}, {hi}{right} {self.unit}'.rstrip()


def _p(name, kind, default, unit, description, **kw) -> Parameter:
    return Parameter(name, kind, default, unit, description, **kw)


_POS = dict(minimum=0.0, min_inclusive=False)
_NONNEG = dict(minimum=0.0)


def _car(name, default, unit, what, **kw) -> Parameter:
    """A float key ``car.NAME`` of the half car: the project's own typical magnitude
    (docs/THEORY.md §11), not any one published vehicle's."""
    return _p(f'car.{name}', 'float', default, unit,
              f"Half car: {what} (project's typical magnitude)", **kw)

SCHEMA: dict[str, Parameter] = {p.name: p for p in [
    _p('vehicle.model', 'str', 'sprung_mass', '',
       'Vehicle model: three-mass sprung vehicle (one wheel, vehicle.*), constant moving '
       'forces (one per wheel, its static load) or the 10-DOF half car (four wheels, car.*)',
       choices=('sprung_mass', 'moving_force', 'half_car')),
    _p('vehicle.axle_layout', 'str', 'single', '',
       'Wheels of vehicle.model=moving_force: one force (single, load of the sprung set) or the '
       'four wheels of the half car (car, loads from its statics); half_car always has four',
       choices=('single', 'car')),
    _p('vehicle.speed', 'float', 90.0, 'm/s',
       'Initial (and target) speed; must stay below the critical speed of the track',
       runtime_setter='set_target_speed', **_POS),
    _p('vehicle.max_acceleration', 'float', 5.0, 'm/s^2',
       'Bound on the acceleration used to ramp run-time speed changes', maximum=100.0, **_POS),
    _p('vehicle.car_body_mass', 'float', 2000.0, 'kg', 'Car body mass per wheel', **_POS),
    _p('vehicle.bogie_mass', 'float', 300.0, 'kg', 'Bogie mass per wheel', **_POS),
    _p('vehicle.wheelset_mass', 'float', 940.0, 'kg', 'Wheelset mass per wheel', **_POS),
    _p('vehicle.secondary_stiffness', 'float', 1.2e5, 'N/m',
       'Secondary suspension stiffness (car body - bogie)', **_POS),
    _p('vehicle.secondary_damping', 'float', 1.25e4, 'N s/m',
       'Secondary suspension damping (car body - bogie)', **_NONNEG),
    _p('vehicle.primary_stiffness', 'float', 1.0e6, 'N/m',
       'Primary suspension stiffness (bogie - wheelset)', **_POS),
    _p('vehicle.primary_damping', 'float', 5.0e3, 'N s/m',
       'Primary suspension damping (bogie - wheelset)', **_NONNEG),
    # Half car (docs/THEORY.md §11, §10): the project's own set of typical magnitudes for a
    # high-speed passenger car on one rail, not any one published vehicle.
    _car('body_mass', 20000.0, 'kg', 'car body mass M_c on one rail', **_POS),
    _car('body_pitch_inertia', 8.5e5, 'kg m^2', 'car body pitch inertia J_c', **_POS),
    _car('bogie_mass', 1600.0, 'kg', 'mass M_b of each bogie', **_POS),
    _car('bogie_pitch_inertia', 1600.0, 'kg m^2', 'pitch inertia J_b of each bogie', **_POS),
    _car('wheelset_mass', 1200.0, 'kg', 'mass m_w of each wheelset on this rail', **_POS),
    _car('secondary_stiffness', 4.0e5, 'N/m',
         'secondary suspension stiffness k_s at each bogie centre', **_POS),
    _car('secondary_damping', 5.0e4, 'N s/m',
         'secondary suspension damping c_s at each bogie centre', **_NONNEG),
    _car('primary_stiffness', 1.0e6, 'N/m', 'primary suspension stiffness k_p at each wheel',
         **_POS),
    _car('primary_damping', 1.0e4, 'N s/m', 'primary suspension damping c_p at each wheel',
         **_NONNEG),
    _car('bogie_spacing', 17.5, 'm', 'distance 2 l_c between the bogie centres',
         maximum=1000.0, **_POS),
    _car('wheelbase', 2.5, 'm',
         'distance 2 l_w between the wheels of a bogie, < car.bogie_spacing',
         maximum=1000.0, **_POS),
    _p('train.cars', 'int', 1, '',
       'Identical cars in the train (half car or a car of moving forces), no couplers',
       minimum=1, maximum=50),
    _p('train.car_spacing', 'float', 25.0, 'm',
       "Distance between the leading wheels of consecutive cars, longer than a car's wheel "
       "span car.bogie_spacing + car.wheelbase", maximum=10000.0, **_POS),
    _p('rail.flexural_rigidity', 'float', 6.12e6, 'N m^2', 'Rail bending stiffness EI', **_POS),
    _p('rail.mass_per_length', 'float', 60.34, 'kg/m', 'Rail mass per length', **_POS),
    _p('foundation.stiffness', 'float', 1.0e7, 'N/m^2',
       'Winkler foundation stiffness k1 (before the transition)', **_POS),
    _p('foundation.damping_ratio', 'float', 0.1, '',
       'Foundation damping ratio zeta; damping per length c = 2 zeta sqrt(k m)',
       maximum=10.0, **_NONNEG),
    _p('transition.position', 'float', 45.0, 'm',
       'Transition point x0, measured from the start of travel of the contact point',
       minimum=-1.0e6, maximum=1.0e6),
    _p('transition.stiffness_ratio', 'float', 1.0, '',
       'k2/k1 beyond the transition; 1 means a uniform track (no transition)',
       maximum=1000.0, runtime_setter='set_stiffness_ratio', **_POS),
    _p('transition.damping_rule', 'str', 'sqrt_stiffness', '',
       'Damping beyond the transition: sqrt_stiffness c2 = 2 zeta sqrt(k2 m), constant c2 = c1',
       choices=('sqrt_stiffness', 'constant')),
    _p('contact.model', 'str', 'hertz', '', 'Wheel-rail contact law',
       choices=('hertz', 'linear')),
    _p('contact.young_modulus', 'float', 2.1e11, 'Pa', "Young's modulus of wheel and rail", **_POS),
    _p('contact.poisson_ratio', 'float', 0.3, '', "Poisson's ratio of wheel and rail",
       maximum=0.5, max_inclusive=False, **_NONNEG),
    _p('contact.wheel_radius', 'float', 0.46, 'm', 'Wheel rolling radius', **_POS),
    _p('contact.rail_radius', 'float', 0.30, 'm', 'Railhead transverse radius', **_POS),
    _p('irregularity.amplitude', 'float', 0.0005, 'm',
       'Amplitude a of the sinusoidal railhead irregularity', maximum=0.05,
       runtime_setter='set_irregularity_amplitude', **_NONNEG),
    _p('irregularity.wavelength', 'float', 1.0, 'm', 'Irregularity wavelength lambda',
       maximum=100.0, **_POS),
    _p('irregularity.ramp_length', 'float', 3.0, 'm',
       'Length x_c over which the irregularity (any kind) ramps in from zero; 0 switches the '
       'ramp off', maximum=1000.0, **_NONNEG),
    # docs/THEORY.md §12: random railhead profiles and a local dip.
    _p('irregularity.kind', 'str', 'sine', '',
       "Railhead profile: the paper's sine (irregularity.amplitude, .wavelength), a random "
       "realisation of irregularity.spectrum, or none (a dip may be added to any)",
       choices=('sine', 'spectrum', 'none')),
    _p('irregularity.spectrum', 'str', 'fra4', '',
       'Spectrum of irregularity.kind=spectrum: US FRA classes 1-6 (6 the best track) or the '
       'German high-speed spectra of low and high interference',
       choices=('fra1', 'fra2', 'fra3', 'fra4', 'fra5', 'fra6', 'german_low', 'german_high')),
    _p('irregularity.seed', 'int', 0, '',
       'Seed of the random phases of irregularity.kind=spectrum: one seed, one realisation',
       **_NONNEG),
    _p('irregularity.min_wavelength', 'float', 1.0, 'm',
       "Shortest wavelength of the random profile's band, at least two elements",
       maximum=1000.0, **_POS),
    _p('irregularity.max_wavelength', 'float', 50.0, 'm',
       "Longest wavelength of the random profile's band, > irregularity.min_wavelength",
       maximum=1000.0, **_POS),
    _p('irregularity.dip_depth', 'float', 0.0, 'm',
       'Depth d of a cosine dip (weld or joint) added to any kind; 0: no dip', maximum=0.05,
       **_NONNEG),
    _p('irregularity.dip_length', 'float', 1.0, 'm', 'Length L_d of the dip, at least two '
       'elements', maximum=100.0, **_POS),
    _p('irregularity.dip_position', 'float', 0.0, 'm',
       'Start x_d of the dip along the track (x from the start of travel)',
       minimum=-1.0e6, maximum=1.0e6),
    _p('track.segments', 'segments', [], '',
       'Stiffness profile: a list of {start_m, stiffness_ratio} (n_j = k_j/k1 from start_m on, '
       'k1 before the first; damping by transition.damping_rule), start_m increasing; empty: '
       'the two-segment shorthand transition.position/stiffness_ratio'),
    _p('mesh.length', 'float', 0.0, 'm',
       "Length of the moving-element domain; 0 = automatic: 30 m ahead of the leading and "
       "behind the last wheel (60 m for one wheel, the paper's)", **_NONNEG),
    _p('mesh.elements', 'int', 0, '',
       "Number of equal elements; 0 = automatic: elements of 0.1 m (600 for 60 m, the paper's)",
       minimum=0, maximum=100000),
    _p('solver.dt', 'float', 0.0005, 's', 'Newmark time step', maximum=0.01, **_POS),
    _p('solver.distance', 'float', 90.0, 'm',
       'Travel of the contact point at which the run ends; 0: unbounded (an endless run, as '
       'sim_node runs by default; a study run needs a finite one)', **_NONNEG),
    _p('analysis.window_reference', 'str', 'transition', '',
       'Origin of the analysis window: the start of travel or the transition point x0',
       choices=('start', 'transition')),
    _p('analysis.window_offset', 'float', -5.0, 'm',
       'Start of the analysis window (episodes counted, DAF taken) relative to its origin'),
    _p('analysis.sustained_window', 'float', 15.0, 'm',
       'Class S when a loss-of-contact episode still starts within this last travel', **_NONNEG),
    _p('gravity', 'float', 9.81, 'm/s^2', 'Gravitational acceleration', **_POS),
]}


class _Loader(yaml.SafeLoader):
    """Safe loader that also reads ``1e7`` and ``1.2e5`` as floats (YAML 1.2 rule)."""


_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)$|^[-+]?[0-9][0-9_]*\.[0-9_]*$'
               r'|^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$'),
    list('-+0123456789.niNI'))


def _yaml(text_or_stream, source: str = 'YAML text'):
    """Parse YAML; a syntax error becomes a ConfigError naming the source and the place."""
    try:
        return yaml.load(text_or_stream, Loader=_Loader)
    except yaml.YAMLError as err:
        mark = getattr(err, 'problem_mark', None)
        where = f' line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        problem = getattr(err, 'problem', None) or str(err).splitlines()[0]
        raise ConfigError(f'{source}:{where}: not valid YAML ({clip(problem)})') from None
    except RecursionError:
        raise ConfigError(f'{source}: not valid YAML (nested too deeply)') from None
    except ValueError as err:  # an integer of more than 4300 digits
        raise ConfigError(f'{source}: not a usable value ({clip(err)})') from None


def load_yaml(path: str | Path) -> Any:
    """Parse a YAML file (UTF-8, at most :data:`MAX_FILE_BYTES`, ``1e7`` read as a float).

    Raises
    ------
    ConfigError
        Naming the file: too large, not UTF-8 text, or not valid YAML.
    OSError
        The file cannot be read (missing, a directory, no permission).
    """
    with open(path, 'rb') as fh:
        data = fh.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(f'{path}: larger than {MAX_FILE_BYTES >> 10} KiB: not a parameter file')
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError as err:
        raise ConfigError(f'{path}: not UTF-8 text (byte 0x{data[err.start]:02x} at offset '
                          f'{err.start}): not a YAML parameter file') from None
    return _yaml(text, str(path))


#: The discretisation: fixed for the lifetime of a simulator (read-only in sim_node).
DISCRETISATION_KEYS = ('mesh.length', 'mesh.elements', 'solver.dt')


def iter_schema() -> Iterator[Parameter]:
    """Parameters in declaration order (for ROS parameter declarations and CLI help)."""
    return iter(SCHEMA.values())


def defaults() -> dict[str, Any]:
    """Flat dotted-key dictionary of all defaults."""
    return {p.name: p.default for p in SCHEMA.values()}


def critical_speed(stiffness: float, flexural_rigidity: float, mass_per_length: float) -> float:
    """Critical speed v_cr = (4 k EI / m^2)^(1/4) of a beam on a Winkler foundation (m/s)."""
    return (4.0 * stiffness * flexural_rigidity / mass_per_length**2) ** 0.25


#: A number written as text: YAML 1.1 loaders read ``2e7`` (no dot) as the string "2e7".
_NUMBER_TEXT = re.compile(r'[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?')


def _number(p: Parameter, value: Any) -> int | float:
    """The number a numeric parameter was given: an int, a float or a number literal as text
    (never a bool, which YAML reads from ``yes``/``no``)."""
    if isinstance(value, str) and _NUMBER_TEXT.fullmatch(value.strip()):
        try:
            value = float(value) if any(c in value for c in '.eE') else int(value)
        except ValueError:  # more than 4300 digits
            raise ConfigError(f'{p.name}={shown(value)} is out of range: allowed '
                              f'{p.range_text()}') from None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f'{p.name}={shown(value)} has the wrong type: expected a number in '
                          f'{p.range_text()}')
    return value


#: A segment's fields, checked as the parameters they stand beside.
SEGMENT_START = Parameter('start_m', 'float', 0.0, 'm', '', minimum=-1.0e6, maximum=1.0e6)
SEGMENT_RATIO = Parameter('stiffness_ratio', 'float', 1.0, '', '', maximum=1000.0, **_POS)
#: Most segments of one profile: a profile is a few change points, not a sampled field.
MAX_SEGMENTS = 1000


def _check_segments(p: Parameter, value: Any) -> list[dict[str, float]]:
    """``track.segments`` as ``[{start_m, stiffness_ratio}]`` of floats, start_m increasing.
    A string is read as YAML (a ROS parameter holds the flow list as text)."""
    if isinstance(value, str):
        value = _yaml(value, f'{p.name}={shown(value)}') if value.strip() else []
    if not isinstance(value, (list, tuple)) or len(value) > MAX_SEGMENTS:
        raise ConfigError(f'{p.name}={shown(value)} is not allowed: expected {p.range_text()} '
                          f'(at most {MAX_SEGMENTS} segments)')
    out: list[dict[str, float]] = []
    for i, seg in enumerate(value):
        where = f'{p.name}[{i}]'
        if not isinstance(seg, Mapping) or set(seg) != {'start_m', 'stiffness_ratio'}:
            raise ConfigError(f'{where}={shown(seg)} is not allowed: expected a mapping of '
                              f'exactly start_m (m) and stiffness_ratio, e.g. '
                              f'{{start_m: 40, stiffness_ratio: 8}}')
        fields = {f.name: _check_value(replace(f, name=f'{where}.{f.name}'), seg[f.name])
                  for f in (SEGMENT_START, SEGMENT_RATIO)}
        if out and fields['start_m'] <= out[-1]['start_m']:
            how = 'overlaps' if fields['start_m'] == out[-1]['start_m'] else 'is unsorted against'
            raise ConfigError(f"{where}.start_m={fields['start_m']:g} m {how} "
                              f"{p.name}[{i - 1}].start_m={out[-1]['start_m']:g} m: each "
                              f"segment runs to the next start, so start_m must increase")
        out.append(fields)
    return out


def _check_value(p: Parameter, value: Any) -> Any:
    if p.kind == 'segments':
        return _check_segments(p, value)
    if p.kind == 'str':
        if not isinstance(value, str) or value not in p.choices:
            raise ConfigError(f'{p.name}={shown(value)} is not allowed: expected {p.range_text()}')
        return value
    value = _number(p, value)
    if p.kind == 'int':
        if isinstance(value, float) and not value.is_integer():
            raise ConfigError(f'{p.name}={shown(value)} must be an integer in {p.range_text()}')
        value = int(value)
    else:
        try:
            value = float(value)  # the integer trap: speed: 70 is the float 70.0
        except OverflowError:
            raise ConfigError(f'{p.name}={shown(value)} is out of range: allowed '
                              f'{p.range_text()}') from None
        if not math.isfinite(value):
            raise ConfigError(f'{p.name}={shown(value)} must be finite, in {p.range_text()}')
    lo_bad = p.minimum is not None and (value < p.minimum or (value == p.minimum and not p.min_inclusive))
    hi_bad = p.maximum is not None and (value > p.maximum or (value == p.maximum and not p.max_inclusive))
    if lo_bad or hi_bad:
        raise ConfigError(f'{p.name}={shown(value)} is out of range: allowed {p.range_text()}')
    return value


def check_values(values: Mapping[str, Any]) -> dict[str, Any]:
    """Each model parameter among ``values`` checked alone and converted (``70`` -> ``70.0``
    for a float); other keys (node settings) pass unchanged. For partial sets, e.g. schedules."""
    return {k: _check_value(SCHEMA[k], v) if k in SCHEMA else v for k, v in values.items()}


#: Fewest time steps per irregularity wavelength, λ/(v Δt): the Newmark period error
#: (2π/N)²/12 is 3 % at N = 10 (the default, 1 m at 90 m/s and 0.5 ms, takes 22).
MIN_STEPS_PER_WAVELENGTH = 10
#: Smallest β·L/2: the static deflection e^(−β|r|) at the clamped ends below 1e-6 of its peak
#: (e^(−14) = 8e-7), so the ends do not load the wheel; the default 60 m has βL/2 = 24.
MIN_DECAY_HALF_LENGTH = 14.0
#: Most time steps of one run, distance/(v Δt): about an hour at ~70 µs per step here; more
#: is a slip (solver.dt=1e-12 would sit at 0 % for ever), not a study.
MAX_STEPS = 5e7


def decay_rate(stiffness: float, flexural_rigidity: float) -> float:
    """β = (k / 4EI)^(1/4) (1/m): the static rail deflection decays like e^(−β|r|)."""
    return (stiffness / (4.0 * flexural_rigidity)) ** 0.25


def _softest_stiffness(cfg: Mapping[str, Any]) -> float:
    ratios = [s['stiffness_ratio'] for s in cfg['track.segments']]
    return cfg['foundation.stiffness'] * min(1.0, cfg['transition.stiffness_ratio'], *ratios)


#: Element length (m) of the default mesh (60 m / 600): the one judged against when the mesh
#: is left to be chosen automatically (mesh.length or mesh.elements 0).
DEFAULT_ELEMENT_LENGTH = 0.1


def element_length(cfg: Mapping[str, Any]) -> float:
    """mesh.length / mesh.elements (m), or :data:`DEFAULT_ELEMENT_LENGTH` for an automatic mesh."""
    length, elements = cfg['mesh.length'], cfg['mesh.elements']
    return length / elements if length > 0 and elements > 0 else DEFAULT_ELEMENT_LENGTH


def sampled_wavelengths(cfg: Mapping[str, Any]) -> dict[str, float]:
    """The wavelengths (m) the railhead profile in use holds, by the key that sets each: the
    sine's, the shortest of a spectrum's band, the dip's length."""
    kind, out = cfg['irregularity.kind'], {}
    if kind == 'sine' and cfg['irregularity.amplitude'] > 0.0:
        out['irregularity.wavelength'] = cfg['irregularity.wavelength']
    elif kind == 'spectrum':
        out['irregularity.min_wavelength'] = cfg['irregularity.min_wavelength']
    if cfg['irregularity.dip_depth'] > 0.0:
        out['irregularity.dip_length'] = cfg['irregularity.dip_length']
    return out


def _stepped(cfg: Mapping[str, Any]) -> bool:
    """True when the foundation changes along the track (a transition or segments)."""
    return cfg['transition.stiffness_ratio'] != 1.0 or bool(cfg['track.segments'])


def _check_track(cfg: Mapping[str, Any]) -> None:
    """One stiffness profile: the segments or the two-segment shorthand, not both."""
    ratio = cfg['transition.stiffness_ratio']
    if cfg['track.segments'] and ratio != 1.0:
        raise ConfigError(f"track.segments={shown(cfg['track.segments'])} and "
                          f"transition.stiffness_ratio={ratio:g} are two stiffness profiles at "
                          f"once: give the segments alone (transition.stiffness_ratio=1) or the "
                          f"shorthand alone (track.segments=[])")


def _check_irregularity(cfg: Mapping[str, Any]) -> None:
    """A band of positive width; no wavelength in use shorter than two elements."""
    lo, hi = cfg['irregularity.min_wavelength'], cfg['irregularity.max_wavelength']
    if lo >= hi:
        raise ConfigError(f'irregularity.min_wavelength={lo:g} m is not below '
                          f'irregularity.max_wavelength={hi:g} m: the band of a random profile '
                          f'needs min_wavelength < max_wavelength')
    element = element_length(cfg)
    for key, wavelength in sampled_wavelengths(cfg).items():
        if wavelength < 2.0 * element:
            raise ConfigError(f'{key}={wavelength:g} m is shorter than two elements (element '
                              f'length {element:.4g} m) and the mesh cannot carry it: allowed '
                              f'{key} >= {2.0 * element:.4g} m, or a finer mesh')


def _check_speed(cfg: Mapping[str, Any]) -> None:
    v_cr = critical_speed(_softest_stiffness(cfg), cfg['rail.flexural_rigidity'],
                          cfg['rail.mass_per_length'])
    if cfg['vehicle.speed'] >= v_cr:
        raise ConfigError(f"vehicle.speed={cfg['vehicle.speed']!r} is out of range: allowed "
                          f"(0, {v_cr:.6g}) m/s, below the critical speed (4 k EI / m^2)^(1/4) "
                          f"of the softer track part")


def _check_mesh(cfg: Mapping[str, Any]) -> None:
    from .layout import wheel_offsets   # layout raises this module's ConfigError
    if len(wheel_offsets(cfg)) > 1:
        return      # several wheels: layout.check_mesh, beta * margin >= 14 beyond the outer wheels
    if cfg['mesh.elements'] % 2:
        raise ConfigError(f"mesh.elements={cfg['mesh.elements']!r} must be even so that the "
                          f"load sits on the middle node: allowed even integers in "
                          f"{SCHEMA['mesh.elements'].range_text()}")
    beta = decay_rate(_softest_stiffness(cfg), cfg['rail.flexural_rigidity'])
    length = cfg['mesh.length']
    if beta * length / 2.0 < MIN_DECAY_HALF_LENGTH:
        raise ConfigError(
            f'mesh.length={length!r} m is too short: the clamped ends must lie where the '
            f'deflection e^(-beta L/2) has died out, beta L/2 >= {MIN_DECAY_HALF_LENGTH:g} with '
            f'beta = (k/4EI)^(1/4) = {beta:.4g} 1/m on the softer foundation k = '
            f'{_softest_stiffness(cfg):.4g} N/m^2, here '
            f'{beta * length / 2.0:.3g}: allowed mesh.length >= '
            f'{2.0 * MIN_DECAY_HALF_LENGTH / beta:.4g} m')


def _check_time_step(cfg: Mapping[str, Any]) -> None:
    """Δt against what moves through the mesh, sampled once per step: a transition or an
    irregularity may move at most one element per step, an irregularity needs at least
    :data:`MIN_STEPS_PER_WAVELENGTH` steps per wavelength. A smooth uniform track has nothing
    to sample: its moving-frame steady state holds at any Δt (test_model_analytic: within 1 %
    at 350 m/s, 0.175 m per step)."""
    v, dt, waves = cfg['vehicle.speed'], cfg['solver.dt'], sampled_wavelengths(cfg)
    rough = bool(waves)
    if not rough and not _stepped(cfg):
        return
    key, wavelength = min(waves.items(), key=lambda kv: kv[1], default=('', math.inf))
    element = element_length(cfg)
    dt_max = min(element, wavelength / MIN_STEPS_PER_WAVELENGTH) / v
    if dt <= dt_max * (1.0 + 1e-12):
        return
    if v * dt > element:
        why = (f'the wheel moves v dt = {v * dt:.4g} m per step, more than one element '
               f'(mesh.length/mesh.elements = {element:.4g} m)')
    else:
        why = (f'{wavelength / (v * dt):.3g} steps per irregularity wavelength '
               f'({key}={wavelength:g} m), fewer than {MIN_STEPS_PER_WAVELENGTH}')
    what = 'an irregularity' if rough else 'a transition'
    raise ConfigError(f'solver.dt={dt!r} s is too large at vehicle.speed={v:g} m/s with {what}: '
                      f'{why}; the moving transition and the irregularity are sampled once per '
                      f'step: allowed solver.dt <= {dt_max:.4g} s at this speed (or '
                      f'vehicle.speed <= {v * dt_max / dt:.4g} m/s at this step)')


def run_steps(config: Mapping[str, Any]) -> float:
    """Time steps of a run at constant speed: solver.distance / (vehicle.speed * solver.dt)."""
    return config['solver.distance'] / (config['vehicle.speed'] * config['solver.dt'])


def _check_step_count(cfg: Mapping[str, Any]) -> None:
    steps = run_steps(cfg)
    if steps > MAX_STEPS:
        raise ConfigError(f"solver.distance={cfg['solver.distance']:g} m at vehicle.speed="
                          f"{cfg['vehicle.speed']:g} m/s with solver.dt={cfg['solver.dt']:g} s "
                          f"is {steps:.3g} steps, more than the {int(MAX_STEPS):,} a run may take: "
                          f"shorten the run or enlarge solver.dt")


def _warn_transition_out_of_reach(cfg: Mapping[str, Any]) -> None:
    front = cfg['solver.distance'] + cfg['mesh.length'] / 2.0
    endless = cfg['solver.distance'] == 0.0   # an endless run reaches every transition
    if not endless and cfg['transition.stiffness_ratio'] != 1.0 and cfg['transition.position'] > front:
        warnings.warn(f"transition.stiffness_ratio={cfg['transition.stiffness_ratio']:g} has no "
                      f"effect: transition.position={cfg['transition.position']:g} m lies beyond "
                      f"the mesh front at the end of the run (solver.distance + mesh.length/2 = "
                      f"{front:g} m)", ConfigWarning, stacklevel=4)


def _check_cross(cfg: dict[str, Any]) -> None:
    """The checks between parameters, in the order a person fixes them."""
    from .layout import check_layout   # layout raises this module's ConfigError
    _check_speed(cfg)
    _check_mesh(cfg)
    check_layout(cfg)
    _check_track(cfg)
    _check_irregularity(cfg)
    _check_time_step(cfg)
    _warn_transition_out_of_reach(cfg)


def check_run(config: Mapping[str, Any]) -> None:
    """Refuse a validated configuration as a whole run to ``solver.distance``: one that ends
    before its analysis window starts (its class would be 0, its DAF null) or takes more than
    :data:`MAX_STEPS` steps (it would sit at 0 %). Not part of :func:`validate`: a model may be
    built for a few steps (a quasi-static profile at 1 mm/s) or to any distance; the study,
    whose result is the analysed run, asks for it.

    Warns
    -----
    ConfigWarning
        When the sustained window covers the whole analysis window: every episode is class S.
    """
    if config['solver.distance'] == 0.0:
        raise ConfigError("solver.distance=0 is an endless run (sim_node's default), which never "
                          "ends and so has no result to analyse: a study run needs "
                          "solver.distance > 0 m")
    _check_step_count(config)
    layout = analysis_layout(config)
    if config['solver.distance'] <= layout['window_start']:
        raise ConfigError(
            f"solver.distance={config['solver.distance']:g} m ends before the analysis window "
            f"starts at {layout['window_start']:g} m (analysis.window_reference="
            f"{config['analysis.window_reference']}, analysis.window_offset="
            f"{config['analysis.window_offset']:g} m): allowed solver.distance > "
            f"{layout['window_start']:g} m")
    if layout['window_end'] - layout['window_start'] <= layout['sustained_window']:
        warnings.warn(f"analysis.sustained_window={layout['sustained_window']:g} m covers the "
                      f"whole analysis window ({layout['window_start']:g} to "
                      f"{layout['window_end']:g} m): every counted episode will be class S",
                      ConfigWarning, stacklevel=2)


def _unknown_key(key: Any, value: Any) -> str:
    """The message for an unknown key: the closest known key, and the keys of its section
    (or the sections), short enough for one line however large the schema grows."""
    close = difflib.get_close_matches(str(key), SCHEMA, n=1)
    hint = f'did you mean {close[0]}? ' if close else ''
    section = str(key).partition('.')[0] + '.'
    same = [k for k in SCHEMA if k.startswith(section)]
    groups = dict.fromkeys(k.partition('.')[0] + '.*' if '.' in k else k for k in SCHEMA)
    allowed = ', '.join(same) if same else ', '.join(groups)
    return f'unknown parameter {clip(key)}={shown(value)}: {hint}allowed keys are {allowed}'


def validate(config: Mapping[str, Any]) -> dict[str, Any]:
    """Check a flat dotted-key configuration and complete it with defaults.

    Raises
    ------
    ConfigError
        For an unknown key, a wrong type (``70`` and ``"2e7"`` are numbers, ``true`` is not),
        NaN/inf, a value out of range, a speed at or above the critical speed, a mesh shorter
        than the rail's decay needs, or a time step that moves a transition or an
        irregularity more than one element per step or under-samples the irregularity. The
        message names the key, the value and the allowed range; a whole run is checked
        further by :func:`check_run`.

    Warns
    -----
    ConfigWarning
        A transition that never enters the mesh.
    """
    unknown = [k for k in config if k not in SCHEMA]
    if unknown:
        raise ConfigError(_unknown_key(unknown[0], config[unknown[0]]))
    cfg = defaults()
    for key, value in config.items():
        cfg[key] = _check_value(SCHEMA[key], value)
    from .layout import resolved   # mesh.length/elements 0 stay automatic: checked as sized
    _check_cross(resolved(cfg))
    return cfg


def flatten(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Flatten nested mappings into dotted keys (``{"a": {"b": 1}} -> {"a.b": 1}``)."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``KEY=VALUE``; the value is read as YAML (``90``, ``1e7``, ``hertz``, ``.nan``)."""
    key, sep, raw = text.partition('=')
    if not sep or not key.strip():
        raise ConfigError(f'override {shown(text)} is not of the form KEY=VALUE')
    return key.strip(), _yaml(raw, f'override {shown(text)}') if raw.strip() else raw


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a flat or nested YAML parameter file into flat dotted keys (not validated)."""
    tree = load_yaml(path) or {}
    if not isinstance(tree, Mapping):
        raise ConfigError(f'{path}: expected a mapping of parameters at the top level, '
                          f'found {type(tree).__name__} {shown(tree)}')
    return flatten(tree)


def load_config(path: str | Path | None = None,
                overrides: Iterable[str] | Mapping[str, Any] = ()) -> dict[str, Any]:
    """Defaults, then the YAML file at ``path``, then ``KEY=VALUE`` overrides; validated.

    Returns
    -------
    dict
        Flat dotted keys -> values for every key of :data:`SCHEMA`.
    """
    cfg: dict[str, Any] = read_yaml(path) if path is not None else {}
    items = overrides.items() if isinstance(overrides, Mapping) else map(parse_override, overrides)
    cfg.update(dict(items))
    return validate(cfg)


def analysis_layout(config: Mapping[str, Any]) -> dict[str, float]:
    """Analysis window of a run: ``window_start``, ``window_end`` and ``sustained_window`` (m)."""
    origin = config['transition.position'] if config['analysis.window_reference'] == 'transition' else 0.0
    return {
        'window_start': origin + config['analysis.window_offset'],
        'window_end': config['solver.distance'],
        'sustained_window': config['analysis.sustained_window'],
    }


@dataclass(frozen=True)
class GridSpec:
    """A study grid file (``config/table3.yaml``, ``config/table5.yaml``).

    ``config``: validated base configuration (the file's ``base`` plus its ``config``);
    ``axes``: ordered ``{key: [values]}`` (rows first); ``run``: extra run layout (e.g.
    ``duration`` in s of travel). The paper's classes live in :mod:`rail_mem_sim.model.paper`.
    """

    config: dict
    axes: dict
    run: dict

    def cases(self) -> Iterator[tuple[tuple[int, ...], dict[str, Any]]]:
        """Each cell's indices and its validated configuration."""
        import itertools
        keys = list(self.axes)
        for idx in itertools.product(*(range(len(v)) for v in self.axes.values())):
            cell = {k: self.axes[k][i] for k, i in zip(keys, idx)}
            if 'duration' in self.run and 'vehicle.speed' in {**self.config, **cell}:
                speed = cell.get('vehicle.speed', self.config['vehicle.speed'])
                cell['solver.distance'] = speed * self.run['duration']
            yield idx, validate({**self.config, **cell})


def load_grid(path: str | Path) -> GridSpec:
    """Read a grid file: base parameter file (relative to it), overrides, axes, run layout."""
    path = Path(path)
    tree = load_yaml(path)
    if not isinstance(tree, Mapping) or not isinstance(tree.get('grid'), Mapping):
        raise ConfigError(f"{path}: not a grid file: expected a 'grid' mapping of axes")
    base = read_yaml(path.parent / tree['base']) if tree.get('base') else {}
    config = validate({**base, **flatten(tree.get('config', {}))})
    axes = dict(tree['grid'])
    for key in axes:
        if key not in SCHEMA:
            raise ConfigError(f'{path}: unknown grid parameter {key!r}')
    return GridSpec(config, axes, dict(tree.get('run', {})))
