"""Drake's model of the same hand, generated from the analytic parameter objects: a
second engine beside MuJoCo (``pip install 'twofinger[drake]'``; everything else runs
without it, and nothing imports pydrake before a Drake run is asked for).

``settings`` holds Drake's contact and solver settings (plain data, no pydrake);
``build`` puts the hand and the object into a MultibodyPlant — the ε coupling as
Drake's coupler constraints, the object on a planar joint, point contact on the link
boxes; ``plant`` steps it with the paper's state in and out and reads its contacts in
the paper's terms.  docs/engines.md compares the two engines' contact models.
"""
