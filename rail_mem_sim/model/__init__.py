"""The physics of rail_mem_sim: a rail on a viscoelastic foundation by the moving element
method, a vehicle on it, Hertz contact that can be lost, Newmark steps (docs/THEORY.md).

numpy, scipy and numba only: no ROS, no bags, no plots. The workflow is a validated
configuration, a model that starts from the steady state, steps, and a summary of the
contact history (here a smooth uniform track, where the wheel load stays the static one):

>>> from rail_mem_sim.model.params import analysis_layout, load_config
>>> from rail_mem_sim.model.solver import TrackVehicleModel
>>> from rail_mem_sim.model.jumps import summarize
>>> config = load_config(overrides=['irregularity.amplitude=0', 'solver.distance=4.5',
...                                 'analysis.window_reference=start', 'analysis.window_offset=0'])
>>> model = TrackVehicleModel(config)
>>> batch = model.advance(1000)           # stops at solver.distance: 4.5 m at 90 m/s
>>> len(batch), round(model.position, 6)
(100, 4.5)
>>> summary = summarize(batch.position, batch.contact_force, batch.in_contact,
...                     model.static_load, analysis_layout(config), batch.time)
>>> summary['jump_class'], round(summary['daf'], 9)
('0', 1.0)

Modules: :mod:`.params` (the parameter schema), :mod:`.solver` (:class:`TrackVehicleModel`),
:mod:`.kernel` (the compiled step), :mod:`.beam`, :mod:`.foundation`, :mod:`.vehicle`,
:mod:`.contact`, :mod:`.irregularity`, :mod:`.newmark`, :mod:`.jumps`, :mod:`.paper`.
"""
