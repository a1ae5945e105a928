"""One Rerun recording per comparison run (the only package that imports rerun).

Entity layout (the y axis is flipped for Rerun's y-down 2D views):

- ``/scene/analytic/**``, ``/scene/mujoco/**``: each model's hand, object outline with
  its orientation mark c → q (:meth:`analytic.shapes.Shape.mark`), contact points,
  contact-force arrows (force on the object, 20 mm per N) and the path of c, at
  50 frames/s; ``/scene`` overlays both, the analytic model as a wide translucent blue
  band under MuJoCo's thin orange line, so that both show where they coincide;
  ``/scene/scale``: a 10 mm bar.  The three scene views share one frame
  (:func:`analytic.kinematics.view_box`): a long force arrow leaves it instead of
  zooming one view out.
- ``/analytic/series/*``, ``/mujoco/series/*``: the compared signals (θ, ψ, c,
  contact forces, slips, τ), each named with its unit, in its model's colour
  (compare/output/style.py; contact 2 lighter); ``/diff/*``: their errors as the
  summary computes them (:func:`compare.analyse.divergence.error_series`: MuJoCo −
  analytic; c and the contact points as distances, NaN where MuJoCo's contact has no
  point), one view per kind, each in the SI prefix its size reads in
  (:func:`.errors.error_axes`), with ``/tolerance/{kind}/hi|lo`` (± the divergence tolerance)
  and ``/onsets/diff/{sig}`` (each onset, a red dot; also on the engine's series,
  ``/onsets/{engine}/{col}``).
- ``/exaggerated/**``: the analytic object and the engine's at the analytic pose plus
  k × its error (:func:`.scene.exaggeration`).
- ``/info/summary``: the verdict and the CLI's lines (:func:`.info.summary_panel`).
- ``/analytic/modes/contact{1,2}``, ``/mujoco/modes/contact{1,2}``: mode codes
  (0 none, 1 stick, 2 slide−, 3 slide+) as scalars; ``/modes/contact{n}/{model}``: the
  same as named states, the lanes of the modes view.
- ``/analytic/residuals/energy_residual`` (J); ``/mujoco/residuals/*``: penetration
  (m), cone violation (N), force at a distance (N) and coupling residual (rad) per
  contact / finger — the physics laws each side should keep; one view each.
- ``/events``: every event of either model (and a MuJoCo failure) as a text log.
- ``/info/*``: scenario, resolved parameters, MuJoCo manifest, status (with a failure
  and its time), the divergence summary, the run id and a key to the colours (static).

Every time-series view names its unit and its colours in its title; legends are off,
so none covers data.  The recording id is ``{scenario}-{mode}-{run_id}``: the run's
content id (:func:`compare.io.content_id`) — two variants of a scenario, or two
modes, never share it; the same inputs give the same id, as they give the same data.

A MuJoCo run that diverged mid-way is recorded up to its failure; its errors cover
that span.

Whole series go in with ``send_columns`` (per-step logging is ~1000× slower); the
blueprint is saved in the file, so opening it shows the divergence layout.

The modules: :mod:`.comparison` writes a comparison's file
(:func:`.comparison.write_recording`) and :mod:`.sweep` a sweep's; :mod:`.layout` is
the blueprint, :mod:`.scene` the 2D scenes, :mod:`.series` the runs' time series and
the events, :mod:`.errors` the errors with their tolerances and onsets, :mod:`.info`
the static documents, :mod:`.stream` the encoding into a file, and :mod:`.common` the
names and readings they share.
"""
