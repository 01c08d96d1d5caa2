"""Files installed with the package for the aircraft: the systemd unit, the example configuration
and the deployment README (links to `deploy/`; `stratos-onboard install-unit` installs them)."""
