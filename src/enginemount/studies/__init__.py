"""Design studies: many variants of one vehicle, run as tasks on dask.distributed (docs/studies.md).

A study file (TOML, :mod:`~enginemount.studies.spec`) names a base vehicle, design variables
(parameter paths with bounds or distributions, :mod:`enginemount.params.paths`), a sampler, the
analyses run on every design and the metrics wanted. ``enginemount study run SPEC --out DIR``
samples the designs (:mod:`~enginemount.studies.designs`), evaluates each as one task
(:func:`~enginemount.studies.evaluate.evaluate_design`, a picklable pure function an optimiser
can call too) and streams the results into ``DIR`` (:mod:`~enginemount.studies.store`,
:mod:`~enginemount.studies.runner`).

The output folder ``DIR``:

``study.toml``
    A copy of the study file as given (byte for byte).
``study.json``
    The study's identity: the resolved spec (every value in SI, paths expanded), the base
    vehicle's table, every design's id, unit-cube sample and variable values, and the package
    version. ``--resume`` refuses a folder whose identity differs from the spec's, naming each
    difference; other tools read the designs and the variables' bounds from here.
``designs/<design>.toml``
    Each design as a vehicle file (ids ``d0000``, ``d0001``, ...), written before it is sent
    out; every command that takes ``--vehicle`` accepts it.
``study.zarr``
    An xarray Dataset (open it with ``xarray.open_zarr``), created whole at the start with
    every design pending and filled in one design at a time (``to_zarr(region=...)``):

    - dimension ``design`` (the ids), with one coordinate per variable (named by its path as
      written in the spec, e.g. ``mounts.rear.rates[2]``) and ``unit_sample`` (design x
      ``variable``: the sampler's point in the unit cube, before the distributions);
    - ``status`` (design): 0 pending, 1 done, 2 failed; ``message`` (design): a failure's
      reason; ``seconds`` (design): the evaluation's wall time;
    - one variable per scalar metric (design), named as in the spec (``engine_mode_1_hz``,
      ``peak:engine_z:5:15``, ...);
    - with ``analyses.modes``: ``mode_frequency_hz`` (design x ``mode``, the 13 undamped modes);
      with ``analyses.static``: ``static_deflection_m`` (design x ``mount`` x ``axis``);
    - with ``analyses.road``: ``road_amplitude`` (design x ``frequency`` x ``quantity``, the
      excitation harmonic's amplitude; units per quantity in the ``unit`` coordinate),
      ``road_phase_deg`` and ``road_converged`` (design x frequency); with ``analyses.engine``
      the same with ``engine_`` and ``engine_speed`` [rpm] x ``order``.

    A design is done once its ``status`` is written (after its data), so a kill at any time
    leaves a readable store: finished designs complete, the rest pending.
``study.csv``
    One row per finished design, appended and flushed as each finishes: the columns ``design``,
    one per variable path as written in the spec, one per scalar metric in the spec's order,
    then ``status`` (``ok`` or ``failed``), ``message`` and ``seconds``. ``--resume`` rewrites it
    from the store first, so it always lists each finished design once.
``failures.csv``
    ``design,message`` for each failed design (absent when none failed).
"""
