"""The observation contract between the suites and the controllers that read them.

The suites (``hut_mj.suite``) build these observations; the controllers (``control``) and the
learned policies (``rl``) read them. Both sides import the layouts and constants from here, one
definition below the suites, so a controller never imports the suite it flies (see
docs/architecture.md):

    control.observations.flocking   the flocking domain (``hut_mj.suite.flocking``)
    control.observations.pathplan   the path-planning domain (``hut_mj.suite.pathplan``)
"""
