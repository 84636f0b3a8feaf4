"""sphframe-scalar: a passive scalar (dye mass fraction ``c``) for sphframe.

The equation :class:`~sphframe_scalar.equation.PassiveScalar` (``kind = "passive_scalar"``)
is registered under the ``sphframe.equations`` entry point; add it to any scene's equation
list. It uses only :mod:`sphframe.api`.
"""

__version__ = "0.1.0"
