"""SystemSpec: the declarative input of the SSP writer (:func:`ssp.writer.build_ssp`).

A system lists its components (name -> FMU file name), its connections
(start component, start connector, end component, end connector), the default
experiment and the names of its parameter sets (the first is bound in the SSD, unless the
writer generates the default binding: ``build_ssp(..., default_set=NAME)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["SystemSpec"]


@dataclass(frozen=True)
class SystemSpec:
    name: str
    description: str
    components: tuple[tuple[str, str], ...]              # (component name, FMU file name)
    connections: tuple[tuple[str, str, str, str], ...]   # (start elem, start conn, end elem, end conn)
    start_time: float = 0.0
    stop_time: float = 20.0
    step_size: float = 1e-3
    parameter_sets: tuple[str, ...] = ()  # names of the sets it ships (the first is the default, unless generated)
    # optional ssc:LinearTransformation per connection: (start elem, start conn) -> (factor, offset)
    transformations: dict = field(default_factory=dict)
