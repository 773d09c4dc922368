"""The pipeline's stages: one module per `mocap-ioc` command, each with ``configure(parser)`` and ``run(args)``."""
