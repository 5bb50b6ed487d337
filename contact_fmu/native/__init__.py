"""The native (C99) run-time core of the law, shipped as package data.

The C files here mirror the Python modules file for file (``tables.c`` ↔
:mod:`contact_fmu.tables`; later ``theory.c``, ``branch.c``, ``machine.c``) and aim at the same
doubles.  :mod:`contact_fmu.native.gen_tables` writes the β-table data from the committed
``tables/`` at build time; :mod:`contact_fmu.native.build` compiles the core with the system C
compiler.  See docs/native.md.
"""
