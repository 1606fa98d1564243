"""Writing files safely (:mod:`ancf2d.io.atomic`)."""
