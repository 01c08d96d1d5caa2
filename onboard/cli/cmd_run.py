"""``stratos-onboard run --config FILE.yaml``: the onboard daemon (systemd Type=notify).

Exit codes: 0 after a clean stop (SIGTERM / SIGINT), 2 for a bad configuration (the message names
the key), 1 if a service failed.
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import signal

from onboard.config import load_config


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser("run", help="run the onboard daemon",
                              description="Run the onboard daemon: Zenoh ground link, MAVSDK autopilot, "
                                          "local path planner, mission state machine.",
                              formatter_class=argparse.RawDescriptionHelpFormatter,
                              epilog="example:\n  stratos-onboard run --config deploy/onboard.sil.yaml")
    p.add_argument("--config", required=True, help="the YAML configuration file")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)            # ConfigError (ValueError) -> "error: ..." and exit 2
    from onboard.supervisor import Supervisor, real_adapters, setup_logging
    setup_logging(cfg.log_level)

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
            logging.getLogger("onboard").exception("daemon failed", extra={"event": "failed"})
            return 1
        return 0

    return asyncio.run(main())
