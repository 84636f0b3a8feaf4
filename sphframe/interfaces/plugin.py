"""The base class of every plugin: a pydantic model that carries the plugin's parameters.

A plugin *is* its configuration. Its class is a pydantic model (parameters, units and ranges in
``Field`` descriptions) that also implements one of the interfaces in :mod:`sphframe.interfaces`.
The ``kind`` field is a ``Literal`` equal to the plugin's entry-point name; it is the tag of the
discriminated unions in :mod:`sphframe.config.models`.
"""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict

from sphframe.text import first_sentence


class PluginSpec(BaseModel):
    """Parameters of one plugin. ``extra="forbid"`` so that a misspelt key is an error."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)

    #: The interface group this plugin belongs to (set by each interface ABC).
    group: ClassVar[str] = ""
    #: The config section its plugins appear in (``kernel``, ``equations``, ...; set by each ABC).
    section: ClassVar[str] = ""

    kind: str

    @classmethod
    def kind_name(cls) -> str:
        """The ``kind`` tag declared by the class (the default of its ``kind`` field)."""
        field = cls.model_fields.get("kind")
        if field is None or not isinstance(field.default, str):
            raise TypeError(f"{cls.__qualname__} must declare kind: Literal['name'] = 'name'")
        return field.default

    @classmethod
    def summary(cls) -> str:
        """The class docstring's first sentence as plain text (maths in Unicode, no markup),
        for plugin tables, the TUI's pickers and the docs (:func:`sphframe.text.first_sentence`)."""
        return first_sentence(cls.__doc__)

    def parameters(self) -> dict[str, Any]:
        """The parameters as a plain dict (what goes into TOML)."""
        return self.model_dump(mode="json")
