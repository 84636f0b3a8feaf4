"""The ``case`` scene: a problem posed by its config (domain, fluid regions, walls, obstacles).

Modules, one job each: :mod:`.models` (the parts), :mod:`.shapes` (which points a shape
covers), :mod:`.fill` (the lattice and the fluid's initial state), :mod:`.walls` (which
lattice points each part takes), :mod:`.validate` (the checks before any particle is built),
:mod:`.scene` (the :class:`~.scene.Case` scene), :mod:`.docs` (the field tables of the docs).
"""
