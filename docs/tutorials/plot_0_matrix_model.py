"""
.. _matrix-model:

The matrix model
================

Placeholder.
"""

# %%
# .. glossary::
#
#    Fv
#       job-sequencing.
#
#    Sv
#       job-start.
#
#    Fr
#       resource requirements.
#
#    Sr
#       resource release.
#
#    Fd
#       dispatching.
#
#    Sd
#       dispatching release.
#
#    u_d
#       dispatching vector.
#
#    O(l)
#       obstacles.
#
#    F_e
#       evasion formation.
import gridform

print(gridform.__version__)
