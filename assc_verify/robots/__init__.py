"""Robots as plug-ins: each package here holds what is specific to one robot the library knows by name.

:mod:`assc_verify.robots.scorbot` is the paper's Scorbot-ER: its parameter table, its angle map, its closed
form (eq. 18) and the dynamics model built on it, the realisation of the table as links, its closed-form IK
and the paper's circle through it, and the robot assembled from them
(:func:`~assc_verify.robots.scorbot.robot.scorbot`).  The compiled engine takes a
:class:`~assc_verify.robot.Robot` (its dynamics model, angle map and reference) and does not name the package.
"""
