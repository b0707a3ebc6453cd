#pragma once
// Plugins are built with hidden visibility; the framework's polymorphic interfaces must stay
// visible so that their type information is shared between libsemesh and every plugin.
#define SEMESH_API __attribute__((visibility("default")))
