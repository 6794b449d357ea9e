"""The geometry kernel the stages share: sampling, rays, sweeps, frames and rest overlaps.

- :mod:`.frames`: an orthonormal frame around a direction, and boxes measured in it.
- :mod:`.sampling`: surface samples, inset vertices and samples, chord error.
- :mod:`.rays`: embree scenes and the layered ray walk (first part a ray enters).
- :mod:`.rest`: each part as the sweeps need it, and what each pair is allowed at rest
  (interfering pairs, tessellation contacts, deep pairs judged on exact volumes).
- :mod:`.sweep`: :class:`CollisionWorld`, swept collision with contact, interference and
  tessellation allowances.
- :mod:`.overlap`: overlap at rest, measured with exact booleans.

It knows nothing of relations or plans. The independent checker (:mod:`glare.verify`) does
not use this package, so one bug here cannot make planner and checker wrong together.

Import the module you need (``from glare.geometry.sweep import CollisionWorld``): this
package imports none of them, so reading a file that only needs the rest overlaps does
not load coal.
"""
