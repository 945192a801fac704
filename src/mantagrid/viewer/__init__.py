"""The browser viewer: a live 3D scene of a run (``mantagrid view``, ``--view``) and the replay
of a run folder (``mantagrid replay``). ``frames`` is the plain data both feed the scene with;
the scene itself needs the ``view`` extra (viser), imported only when a viewer starts."""
