"""The supervisor service: trials over REST and WebSocket on the rigs, logged to SQLite.

``app.create_app`` builds the FastAPI app; its lifespan runs a ``supervisor.Supervisor``
that owns the trial log (``trial_store``, ``step_writer``), the live feeds (``feeds``), one
``rig_session.RigSession`` per rig (each rig in a process of its own, ``rig_process``,
reached through ``rig_link`` with the messages of ``rig_protocol``; its jobs are
``rig_jobs``, a trial's steps come back to ``trial_sink``) and the 3D view (``viewer``).
A trial is prepared and run by ``trial_runner`` through ``sim.episode.run_episode``.
Before the app starts, ``listen`` binds the port, ``db`` checks the database and
``db_lock`` makes this server its only owner; ``request_guard`` (with ``json_body``)
refuses foreign Host names and oversized, stalled or malformed bodies before any route.
Errors: ``errors`` (the package's tree, mapped to HTTP by ``http_errors``). See
docs/api.md.
"""
