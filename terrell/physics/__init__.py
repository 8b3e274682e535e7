"""The physics of terrell in NumPy (float64), with no GPU: the CPU reference of every shader.

- :mod:`terrell.physics.lorentz` — boosts, the Lorentz factor, stable as β → 1;
- :mod:`terrell.physics.light` — light rays as null 4-vectors, aberration, the Doppler factor;
- :mod:`terrell.physics.projection` — the frame's camera, projection and tessellation factors;
- :mod:`terrell.physics.worldlines` — camera worldlines and orientations;
- :mod:`terrell.physics.motion` — object trajectories and spins (eq 12, 13);
- :mod:`terrell.physics.vertex_speed` — how fast eq 13 moves the vertices of an orbiting object;
- :mod:`terrell.physics.retarded` — retarded (emission) times (eq 14, 15);
- :mod:`terrell.physics.spectra` — blackbodies, the Doppler shift, CIE colour matching;
- :mod:`terrell.physics.shading` — Phong shading in the object's frame.

Units: c = 1, 4-vectors (t, x, y, z), metric (+, −, −, −).
"""
