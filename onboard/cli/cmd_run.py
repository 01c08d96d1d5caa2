"""``stratos-onboard run --config FILE.yaml``: the onboard daemon (systemd Type=notify).

The log is one JSON object per line on stderr; under systemd each line carries its syslog
priority (``journalctl -u stratos-onboard -p warning``: `onboard.adapters.journal`).
Before the Zenoh session opens, every listen endpoint is probed: one already in use is a
configuration error naming its key (``zenoh.listen[0]``), never a traceback.

Exit codes: 0 after a clean stop (SIGTERM / SIGINT), 2 for a bad configuration or an endpoint
that cannot be had (the message names the key), 1 if a service failed.
"""

from __future__ import annotations

import argparse

from shared.cli import CliError, add_json


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser("run", help="run the onboard daemon",
                              description=__doc__,
                              epilog="example:\n  stratos-onboard run --config deploy/onboard.sil.yaml")
    p.add_argument("--config", required=True, help="the YAML configuration file")
    add_json(p, "a start-up error (the log is JSON lines on stderr in any case)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import asyncio
    import logging
    import signal

    from onboard.adapters.endpoints import bind_error_key, listen_problems
    from onboard.adapters.journal import setup_logging
    from onboard.config import ConfigError, load_config
    cfg = load_config(args.config)            # ConfigError (ValueError) -> "error: ..." and exit 2
    problems = listen_problems(cfg.zenoh.listen)
    if problems:
        raise CliError(f"{args.config}: " + "; ".join(problems), problems[0].split(":", 1)[0])
    from onboard.adapters.allocator import tune_allocator
    from onboard.supervisor import Supervisor, real_adapters
    setup_logging(cfg.log_level)
    tune_allocator()                   # before Zenoh's and MAVSDK's threads start
    log = logging.getLogger("onboard")

    async def main() -> int:
        stop = asyncio.Event()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGTERM, signal.SIGINT):
            loop.add_signal_handler(sig, stop.set)
        sup = Supervisor(cfg, real_adapters(cfg))
        try:
            await sup.run(stop)
        except BaseException as exc:   # noqa: BLE001 - report any service failure, exit non-zero
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            key = bind_error_key(exc, cfg.zenoh.listen)
            if key is not None:        # lost the race for the port after the probe
                raise ConfigError(f"{args.config}: {key}: already in use ({exc})") from None
            log.exception("daemon failed", extra={"event": "failed"})
            return 1
        return 0

    return asyncio.run(main())
