# A spoken response to robot references as it is made: speech with the emotion's prosody, the
# streaming generator window by window, the decoded SMPL-X motion retargeted online, each new
# chunk of 50 Hz references handed on at once (the deploy tool's live mode, the dialogue loop).
sh_library(NAME live DIR ${CMAKE_CURRENT_SOURCE_DIR}
           DEPS sh::generate sh::retarget sh::control sh::robot sh::body sh::motion sh::core
           PRIVATE_DEPS sh::speech sh::synthetic sh::io)
