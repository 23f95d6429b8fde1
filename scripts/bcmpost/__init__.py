"""Post-processing of impact results that needs no YADE: the output quantities of an impact from its
energies (MODEL.md §5), results files, fits and figures. Importable from plain python3 and from YADE."""
