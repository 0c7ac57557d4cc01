"""Robot plug-ins shipped with the library: each package here holds what is specific to one robot.

A robot plug-in is found through its entry point in the group ``assc_verify.robots`` (a
:class:`~assc_verify.robot.RobotPlugin`), as any installed package's is (:mod:`assc_verify.plugins`, the
composition root, finds them; nothing of the numerical core imports this package, an import-linter contract
keeps it so).  :mod:`assc_verify.robots.scorbot` is the paper's Scorbot-ER: its parameter table, its angle map,
its closed form (eq. 18) and the dynamics model built on it, the realisation of the table as links, its
closed-form IK and the paper's circle through it, the robot assembled from them
(:func:`~assc_verify.robots.scorbot.robot.scorbot`) and its plug-in (``scorbot``,
:data:`~assc_verify.robots.scorbot.plugin.PLUGIN`).
"""
