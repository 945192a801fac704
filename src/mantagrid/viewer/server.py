"""The viser server of a viewer: bound to 127.0.0.1 unless asked otherwise.

Everything that starts a viewer goes through :func:`start_server`, which gives one line
naming ``pip install 'mantagrid[view]'`` when viser is missing (a ``MissingExtraError``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mantagrid.errors import ConfigError, MissingExtraError, require_extra

if TYPE_CHECKING:
    import viser

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


def require_viser() -> None:
    """Raise :class:`MissingExtraError` naming the ``view`` extra unless viser imports."""
    require_extra("viser", "view")


def start_server(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT) -> viser.ViserServer:
    """A viser server on ``host``:``port`` (port 0: a free one; see ``get_port()``)."""
    require_viser()
    if not 0 <= port <= 65535:
        raise ConfigError(f"--port: {port} is not a port number (0 to 65535)")
    try:
        import viser
    except ImportError as err:  # installed but broken
        raise MissingExtraError(
            f"viser does not import ({err}); install it with: pip install 'mantagrid[view]'"
        ) from None
    try:
        return viser.ViserServer(host=host, port=port, verbose=False)
    except OSError as err:
        raise ConfigError(f"cannot serve the viewer on {host}:{port}: {err.strerror}") from None


def url_of(server: viser.ViserServer) -> str:
    """The page's address."""
    return f"http://{server.get_host()}:{server.get_port()}"
