"""Runs programs against a Platform at the control rate: the one episode loop and its
programs.

- :mod:`.loop`: :func:`~.loop.run_episode`, the loop every job, experiment and command goes
  through (programs, arbiter, compensator, supervisor, recorders);
- :mod:`.programs`: the program protocol, phases and their arbiter roles;
- :mod:`.reach_config`, :mod:`.reach_program`, :mod:`.reach`: one object to one target;
- :mod:`.parallel`: many objects at once (followers, barrier, replans, compensation);
- :mod:`.task_file`: the task files of ``mantagrid plan`` and ``mantagrid run``;
- :mod:`.reach_job`, :mod:`.multi_job`: those runs as jobs with a run folder.

Imports the pure layers, ``platform`` (the contract and the registry, never a backend
directly), ``recording``, ``progress`` and ``plotting``; never MuJoCo or serial.
"""
