// SPLATCAST_VK_TRY: return an Error naming the call and the VkResult (and its code) when a Vulkan call fails.
#pragma once

#include "splatcast/vk/context.h"

#define SPLATCAST_VK_TRY(call, what)                                                                        \
  do {                                                                                                       \
    const VkResult vk_result_ = (call);                                                                      \
    if (vk_result_ != VK_SUCCESS) return ::splatcast::core::make_error(::splatcast::vk::error_code(vk_result_), "vulkan: {} failed: {}", what, ::splatcast::vk::result_name(vk_result_)); \
  } while (0)
