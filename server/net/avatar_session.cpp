// The avatar session on the server's two WebSocket layers: the bare socket and TLS.
#include "net/avatar_session_impl.h"

namespace embody::server {

template class AvatarSession<Socket>;
template class AvatarSession<TlsStream>;

}  // namespace embody::server
