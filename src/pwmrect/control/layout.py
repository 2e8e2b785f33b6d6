"""Array layouts shared by the compiled loop and every controller kernel.

A controller kernel has the signature ``step(p, s, t, meas, ref, out)``:

* ``p`` -- float64 parameters (gains, nominal plant values), never written;
* ``s`` -- float64 controller state, updated in place (this is the controller's memory);
* ``t`` -- sampling instant [s];
* ``meas`` -- measurement vector, layout ``M_*`` below (grid-voltage-oriented frame,
  amplitude-invariant Park transform);
* ``ref`` -- raw references at this instant, layout ``R_*`` (physical units);
* ``out`` -- written: ``out[0:2]`` the dq duty ratios ``(d_d, d_q)`` with ``v_dq = d_dq v_dc``,
  ``out[2:2+N_INTERNAL]`` controller internals (estimates, filtered references...).
"""

from __future__ import annotations

#: measurement vector: i_d [A], i_q [A], v_dc [V], e_d [V], e_q [V], omega [rad/s],
#: saturated at the previous sample (1.0 / 0.0) as reported by the modulator stage.
M_I_D, M_I_Q, M_V_DC, M_E_D, M_E_Q, M_OMEGA, M_SATURATED = range(7)
N_MEAS = 7

#: reference vector: v_dc* [V], Q* [var] (physical three-phase reactive power).
R_V_DC, R_Q = range(2)
N_REF = 2

#: number of internal signals a controller may expose (unused slots stay NaN).
N_INTERNAL = 6
N_OUT = 2 + N_INTERNAL
